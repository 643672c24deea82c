// Shader sources: embedding and the FISHMODEL_SHADER_DIR override. No GL context needed.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "geom/error.h"
#include "gl/shaders.h"

namespace fish::gl::test {
namespace {

const char* const k_shaderFiles[] = {"canvas.vert", "canvas.frag"};

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class ShaderSource : public ::testing::Test {
 protected:
  void SetUp() override { unsetenv("FISHMODEL_SHADER_DIR"); }
  void TearDown() override { unsetenv("FISHMODEL_SHADER_DIR"); }
};

TEST_F(ShaderSource, EveryShaderStartsWithTheVersionLine) {
  for (const char* name : k_shaderFiles) {
    const std::string source = shaderSource(name);
    EXPECT_EQ(source.rfind("#version 450 core\n", 0), 0u) << name;
  }
}

TEST_F(ShaderSource, EmbeddedBytesEqualTheFilesInShaders) {
  for (const char* name : k_shaderFiles) {
    const auto path = std::filesystem::path(FISH_SOURCE_DIR) / "shaders" / name;
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    EXPECT_EQ(shaderSource(name), readFile(path)) << name;
  }
}

TEST_F(ShaderSource, OverrideFolderTakesPrecedenceFileByFile) {
  const auto dir = std::filesystem::path(FISH_BINARY_DIR) / "tests" / "gl" / "shader_override";
  std::filesystem::create_directories(dir);
  const std::string live = "#version 450 core\n// edited live\nvoid main() {}\n";
  {
    std::ofstream out(dir / "canvas.frag", std::ios::binary);
    out << live;
  }
  std::filesystem::remove(dir / "canvas.vert");
  const std::string embeddedVert = shaderSource("canvas.vert");
  setenv("FISHMODEL_SHADER_DIR", dir.c_str(), 1);
  EXPECT_EQ(shaderSource("canvas.frag"), live);
  EXPECT_EQ(shaderSource("canvas.vert"), embeddedVert) << "files missing from the folder fall back to embedded";
  std::filesystem::remove_all(dir);
}

TEST_F(ShaderSource, UnknownOrPathLikeNamesThrow) {
  for (const char* name : {"missing.frag", "", "../shaders/canvas.frag", "/etc/passwd", ".."}) {
    try {
      shaderSource(name);
      ADD_FAILURE() << "expected fish::Error for '" << name << "'";
    } catch (const fish::Error& e) {
      EXPECT_EQ(e.code(), ExitCode::Software) << name;
    }
  }
}

}  // namespace
}  // namespace fish::gl::test
