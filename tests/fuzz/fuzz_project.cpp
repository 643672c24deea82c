// libFuzzer target: project files (.fishproj) through fish::io::parseProject, the text core of io::loadProject.
// Contract checked: bad input throws fish::Error(DataErr) and nothing else; a project that parses serializes again
// and that text parses too.
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "geom/project.h"
#include "io/project_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fish::Project project;
  try {
    project = fish::io::parseProject(std::string(reinterpret_cast<const char*>(data), size), "fuzz.fishproj");
  } catch (const fish::Error& e) {
    fish::fuzz::expectDataError(e);
    return 0;
  }
  std::string again;
  try {
    again = fish::io::serializeProject(project);
  } catch (const fish::Error& e) {
    fish::fuzz::contractBroken("a parsed project cannot be serialized again", e.what());
  }
  try {
    fish::io::parseProject(again, "fuzz-resaved.fishproj");
  } catch (const fish::Error& e) {
    fish::fuzz::contractBroken("a re-serialized project does not parse", e.what());
  }
  return 0;
}
