#pragma once
// Small helpers shared by the test suites (header-only; tests/ is on every test's include path).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "geom/error.h"

namespace fish::test {

// Every fish folder of the shared photo set (FISH_DATA_DIR) that has `marker`, sorted by name.
inline std::vector<std::string> sharedFishNames(const char* marker = "photo.png") {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(FISH_DATA_DIR, ec))
    if (e.is_directory() && fs::exists(e.path() / marker)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

// Runs f and expects a fish::Error with `code` whose one-line message contains every one of `needles`.
template <class F>
void expectError(F&& f, ExitCode code, std::initializer_list<std::string> needles) {
  try {
    f();
    ADD_FAILURE() << "no error thrown";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.code(), code) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    for (const std::string& n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "'" << n << "' not in: " << msg;
  }
}

// The exit code of the fish::Error f throws, or ExitCode::Ok when it throws none.
template <class F>
ExitCode codeOf(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.code();
  }
  return ExitCode::Ok;
}

template <class F>
void expectError(F&& f, ExitCode code, const std::string& needle) {
  expectError(std::forward<F>(f), code, {needle});
}

// Whole file as bytes (empty when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void writeBytes(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

// One argument for /bin/sh: single-quoted, embedded quotes escaped.
inline std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace fish::test
