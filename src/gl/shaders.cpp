#include "gl/shaders.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "geom/error.h"

namespace fish::gl {

// Generated at build time by fish_embed_files (cmake/EmbedFiles.cmake) from shaders/*; data() == nullptr when
// unknown.
std::string_view embeddedShader(std::string_view name);

std::string shaderSource(std::string_view name) {
  // Plain file names only: the override folder must not be escaped with "../" or an absolute path.
  if (name.empty() || name.find('/') != std::string_view::npos || name.find('\\') != std::string_view::npos ||
      name == "." || name == "..")
    throw Error(ExitCode::Software, "shader name '" + std::string(name) + "' is not a plain file name");

  if (const char* dir = std::getenv("FISHMODEL_SHADER_DIR"); dir != nullptr && *dir != '\0') {
    const std::filesystem::path path = std::filesystem::path(dir) / std::string(name);
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec)) {
      std::ifstream in(path, std::ios::binary);
      if (!in) throw Error(ExitCode::Software, "cannot open shader " + path.string());
      std::ostringstream text;
      text << in.rdbuf();
      return text.str();
    }
  }
  const std::string_view embedded = embeddedShader(name);
  if (embedded.data() == nullptr)
    throw Error(ExitCode::Software, "unknown shader '" + std::string(name) + "' (not embedded from shaders/)");
  return std::string(embedded);
}

}  // namespace fish::gl
