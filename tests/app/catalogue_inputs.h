#pragma once
// Pieces of the bad-input catalogues (header-only; for tests linked with fish_io and gtest): the inputs they break
// (the built and the hand-made model as .glb bytes, the full synthetic project as text, each made once per test
// binary since building the model and encoding its textures is the slow part), a setup that writes files into a
// case's folder, "@rel" arguments, and the expectations on a child's outcome every case shares.
#include <algorithm>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "app/app_test_util.h"

#include "io/io_test_model.h"
#include "io/io_test_project.h"
#include "io/model_file.h"
#include "io/project_file.h"
#include "support/test_support.h"

namespace fish::test {

inline std::string toString(const std::vector<std::uint8_t>& v) { return std::string(v.begin(), v.end()); }

inline const FishModel& builtModel() {
  static const FishModel m = io::test::makeBuiltModel();
  return m;
}
inline const std::string& builtGlb() {
  static const std::string s =
      toString(io::encodeModelGlb(builtModel(), bodyMesh(builtModel()), finMeshes(builtModel())));
  return s;
}
inline const std::string& handGlb() {
  static const std::string s = [] {
    const FishModel m = io::test::makeHandModel();
    return toString(io::encodeModelGlb(m, bodyMesh(m), finMeshes(m)));
  }();
  return s;
}

inline const std::string& projectText() {
  static const std::string s = io::serializeProject(io::test::makeFullProject());
  return s;
}
// The full project's JSON with one change.
inline std::string projectWith(const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j = nlohmann::json::parse(projectText());
  edit(j);
  return j.dump();
}

using Files = std::vector<std::pair<std::string, std::string>>;  // relative path, bytes
// A case setup that writes `f` (folders created as needed).
inline std::function<void(const std::filesystem::path&)> files(Files f) {
  return [f = std::move(f)](const std::filesystem::path& dir) {
    for (const auto& [rel, bytes] : f) {
      std::filesystem::create_directories((dir / rel).parent_path());
      writeBytes(dir / rel, bytes);
    }
  };
}

// The arguments with "@rel" (anywhere in one) replaced by the path dir / rel.
inline std::vector<std::string> caseArgs(const std::vector<std::string>& args, const std::filesystem::path& dir) {
  std::vector<std::string> out;
  for (const std::string& a : args) {
    const std::size_t at = a.find('@');
    out.push_back(at == std::string::npos ? a : a.substr(0, at) + (dir / a.substr(at + 1)).string());
  }
  return out;
}

// What every case expects of the child: no signal (14 is the time limit: a hang), exit status `code`, and either
// (code 0) `needle` on stdout and nothing on stderr, or `needle` in one line "fishmodel: ..." on stderr (plus the
// --help hint after a usage error, 64) and nothing on stdout.
inline void expectOutcome(const ChildResult& r, int code, const std::string& needle) {
  EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal << " (14: the time limit, a hang); stderr: " << r.err;
  EXPECT_LT(r.status, 128) << r.err;
  EXPECT_EQ(r.status, code) << "stderr: " << r.err << "\nstdout: " << r.out;
  if (code == 0) {
    EXPECT_NE(r.out.find(needle), std::string::npos) << "'" << needle << "' not in stdout: " << r.out;
    EXPECT_TRUE(r.err.empty()) << r.err;
  } else {
    EXPECT_NE(r.err.find(needle), std::string::npos) << "'" << needle << "' not in stderr: " << r.err;
    EXPECT_EQ(r.err.rfind("fishmodel: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), code == 64 ? 2 : 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

}  // namespace fish::test
