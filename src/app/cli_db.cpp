// `fishmodel db add|list|remove|rename`: the model database (io::ModelDatabase, a folder of .glb files plus index.json).
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <iostream>
#include <string>
#include <vector>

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
    "       fishmodel db remove NAME [--db DIR]\n"
    "       fishmodel db rename FROM TO [--db DIR]\n"
    "\n"
    "The model database: a folder of fishmodel .glb files with an index (index.json) rebuilt when missing or stale.\n"
    "\n"
    "  add MODEL.glb   loads the model (a file that does not load as a fishmodel model is refused, exit 65) and\n"
    "                  copies it into the folder as NAME.glb (atomic write; never over an existing file, even\n"
    "                  with other `db` commands running at the same time)\n"
    "  --name NAME     1..64 characters of [A-Za-z0-9_.-], not starting with '.' or '-' (default: the file name,\n"
    "                  made valid; \"-2\", \"-3\", ... appended when taken); an explicit NAME that is taken is refused\n"
    "                  (exit 64)\n"
    "  list            prints {\"database\",\"models\":[{\"name\",\"file\",\"size\",\"fins\":[kinds],\"broken\",\n"
    "                  \"error\"}]} on stdout, sorted by name\n"
    "  remove NAME     deletes NAME.glb from the folder\n"
    "  rename FROM TO  renames FROM.glb to TO.glb (same bytes); TO follows the --name rules and must be free\n"
    "  --db DIR        the database folder (default $XDG_DATA_HOME/fishmodel/models, else\n"
    "                  ~/.local/share/fishmodel/models); `add` creates it, the others need it to exist (exit 66)\n"
    "\n"
    "Concurrent commands on one folder are serialised by a lock on DIR/.lock (waited for up to\n"
    "FISHMODEL_LOCK_WAIT seconds, default 30, then exit 75). Files whose names are not printable UTF-8 are not\n"
    "models of the database (skipped). A model whose file changed in place is re-hashed (SHA-256) and re-read; an\n"
    "unreadable one is listed broken.\n"
    "\n"
    "add prints {\"name\",\"file\",\"models\"}, remove {\"removed\":NAME,\"models\"}, rename\n"
    "{\"renamed\":{\"from\",\"to\"},\"models\"} (models: how many the database now holds). An unknown NAME or\n"
    "FROM, an invalid or taken TO: exit 64, nothing changed.\n";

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

// Makes the database folder and its missing parents, returning those this process made, innermost first (a folder
// that another process makes meanwhile is not ours).
std::vector<fs::path> makeFolders(const fs::path& target) {
  std::vector<fs::path> missing;
  struct stat st {};
  for (fs::path p = target; !p.empty() && ::lstat(p.c_str(), &st) != 0 && errno == ENOENT; p = p.parent_path()) {
    missing.push_back(p);
    if (p.parent_path() == p) break;
  }
  std::vector<fs::path> made;
  for (auto it = missing.rbegin(); it != missing.rend(); ++it)
    if (::mkdir(it->c_str(), 0777) == 0) made.insert(made.begin(), *it);
  return made;  // what could not be made is reported by ModelDatabase
}

int addModel(const fs::path& db, const fs::path& glb, const std::string& name) {
  std::error_code ec;
  fs::path target = fs::absolute(db, ec);
  if (ec) target = db;
  target = target.lexically_normal();
  if (!target.has_filename() && target.has_parent_path()) target = target.parent_path();  // "db/" -> "db"
  const std::vector<fs::path> made = makeFolders(target);
  try {
    io::ModelDatabase database(db, /*create=*/true);
    const std::string used = database.add(glb, name);
    const std::vector<io::ModelEntry>& entries = database.entries();
    std::string file;
    for (const io::ModelEntry& e : entries)
      if (e.name == used) file = e.file.string();
    printJson({{"name", used}, {"file", file}, {"models", entries.size()}});
    return 0;
  } catch (...) {
    // A database folder this call made goes again, unless another process has put something in it meanwhile.
    if (!made.empty() && made.front() == target && io::ModelDatabase::removeIfEmpty(target))
      for (std::size_t i = 1; i < made.size(); ++i) ::rmdir(made[i].c_str());  // only if empty
    throw;
  }
}

}  // namespace

int runDb(std::span<const std::string_view> args) {
  for (std::string_view a : args)
    if (a == "--help" || a == "-h") {
      std::cout << k_dbUsage;
      return 0;
    }
  if (args.empty()) usage("db needs a subcommand: add, list, remove or rename");
  const std::string_view sub = args[0];
  // Positional arguments each subcommand takes after its name.
  std::size_t wanted = 0;
  if (sub == "add" || sub == "remove")
    wanted = 1;
  else if (sub == "rename")
    wanted = 2;
  else if (sub != "list")
    usage("unknown db subcommand '" + std::string(sub) + "' (use add, list, remove or rename)");

  fs::path db;
  std::vector<std::string> positional;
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
    } else if (positional.size() < wanted) {
      positional.emplace_back(arg);
    } else {
      usage("unexpected argument '" + std::string(arg) + "'");
    }
  }
  if (positional.size() < wanted) {
    const char* missing = sub == "add" ? "MODEL.glb" : sub == "remove" ? "NAME" : positional.empty() ? "FROM" : "TO";
    usage("db " + std::string(sub) + ": missing " + missing);
  }
  if (haveName && !io::isValidModelName(name))
    usage("--name '" + name + "' is not a valid model name (1..64 of [A-Za-z0-9_.-], not starting with '.' or '-')");
  if (sub == "rename" && !io::isValidModelName(positional[1]))
    usage("cannot rename to '" + positional[1] +
          "': not a valid model name (1..64 of [A-Za-z0-9_.-], not starting with '.' or '-')");
  if (db.empty()) db = io::defaultDatabasePath();

  if (sub == "add") return addModel(db, fs::path(positional[0]), name);
  io::ModelDatabase database(db, /*create=*/false);
  if (sub == "list") {
    nlohmann::json models = nlohmann::json::array();
    for (const io::ModelEntry& e : database.list()) models.push_back(entryJson(e));
    printJson({{"database", database.folder().string()}, {"models", models}});
    return 0;
  }
  // The counts are the database as this operation left it (io::ModelDatabase::entries), under its lock.
  if (sub == "remove") {
    database.remove(positional[0]);
    printJson({{"removed", positional[0]}, {"models", database.entries().size()}});
    return 0;
  }
  if (sub == "rename") {
    database.rename(positional[0], positional[1]);
    printJson({{"renamed", {{"from", positional[0]}, {"to", positional[1]}}}, {"models", database.entries().size()}});
    return 0;
  }
  return 0;  // not reached: every subcommand returned above
}

}  // namespace fish::cli
