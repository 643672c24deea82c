// `fishmodel db add|list`: the model database (io::ModelDatabase, a folder of .glb files plus index.json).
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "cli_common.h"
#include "geom/error.h"
#include "io/model_database.h"

namespace fish::cli {

namespace fs = std::filesystem;

const char* const k_dbUsage =
    "usage: fishmodel db add MODEL.glb [--name NAME] [--db DIR]\n"
    "       fishmodel db list [--db DIR]\n"
    "\n"
    "The model database: a folder of fishmodel .glb files with an index (index.json) rebuilt when missing or stale.\n"
    "\n"
    "  add MODEL.glb   loads the model (a file that does not load as a fishmodel model is refused, exit 65) and\n"
    "                  copies it into the folder as NAME.glb (atomic write)\n"
    "  --name NAME     1..64 characters of [A-Za-z0-9_.-], not starting with '.' or '-' (default: the file name,\n"
    "                  made valid; \"-2\", \"-3\", ... appended when taken); an explicit NAME that is taken is refused\n"
    "  list            prints {\"database\",\"models\":[{\"name\",\"file\",\"size\",\"fins\":[kinds],\"broken\",\n"
    "                  \"error\"}]} on stdout, sorted by name\n"
    "  --db DIR        the database folder (default $XDG_DATA_HOME/fishmodel/models, else\n"
    "                  ~/.local/share/fishmodel/models); `add` creates it, `list` needs it to exist (exit 66)\n"
    "\n"
    "add prints {\"name\",\"file\",\"models\"} (models: how many the database now holds).\n";

namespace {

nlohmann::json entryJson(const io::ModelEntry& e) {
  nlohmann::json fins = nlohmann::json::array();
  for (Part p : e.fins) fins.push_back(std::string(partName(p)));
  return {{"name", e.name},
          {"file", e.file.string()},
          {"size", e.size},
          {"fins", fins},
          {"broken", e.broken},
          {"error", e.broken ? nlohmann::json(e.error) : nlohmann::json(nullptr)}};
}

}  // namespace

int runDb(std::span<const std::string_view> args) {
  for (std::string_view a : args)
    if (a == "--help" || a == "-h") {
      std::cout << k_dbUsage;
      return 0;
    }
  if (args.empty()) usage("db needs a subcommand: add or list");
  const std::string_view sub = args[0];
  if (sub != "add" && sub != "list") usage("unknown db subcommand '" + std::string(sub) + "' (use add or list)");

  fs::path db, model;
  std::string name;
  bool haveName = false;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string_view arg = args[i];
    auto value = [&]() -> std::string_view {
      if (i + 1 >= args.size()) usage(std::string(arg) + " needs a value");
      return args[++i];
    };
    if (arg == "--db") {
      db = fs::path(std::string(value()));
      if (db.empty()) usage("--db needs a folder");
    } else if (arg == "--name" && sub == "add") {
      name = std::string(value());
      haveName = true;
    } else if (arg.starts_with("-") && arg != "-") {
      usage("unknown option '" + std::string(arg) + "'");
    } else if (sub == "add" && model.empty()) {
      model = fs::path(std::string(arg));
    } else {
      usage("unexpected argument '" + std::string(arg) + "'");
    }
  }
  if (sub == "add" && model.empty()) usage("missing MODEL.glb");
  if (haveName && !io::isValidModelName(name))
    usage("--name '" + name + "' is not a valid model name (1..64 of [A-Za-z0-9_.-], not starting with '.' or '-')");
  if (db.empty()) db = io::defaultDatabasePath();

  if (sub == "list") {
    io::ModelDatabase database(db, /*create=*/false);
    nlohmann::json models = nlohmann::json::array();
    for (const io::ModelEntry& e : database.list()) models.push_back(entryJson(e));
    std::cout << nlohmann::json{{"database", database.folder().string()}, {"models", models}}.dump() << std::endl;
    return 0;
  }
  io::ModelDatabase database(db, /*create=*/true);
  const std::string used = database.add(model, name);
  const std::vector<io::ModelEntry>& entries = database.list();
  std::string file;
  for (const io::ModelEntry& e : entries)
    if (e.name == used) file = e.file.string();
  std::cout << nlohmann::json{{"name", used}, {"file", file}, {"models", entries.size()}}.dump() << std::endl;
  return 0;
}

}  // namespace fish::cli
