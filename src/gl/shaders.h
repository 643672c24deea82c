#pragma once
// Shader sources from shaders/, embedded into the binary at build time (cmake/EmbedFiles.cmake). When the
// environment variable FISHMODEL_SHADER_DIR names a folder, files there take precedence (live editing).
#include <string>
#include <string_view>

namespace fish::gl {

// Source of shaders/<name>; throws fish::Error(Software) when unknown.
std::string shaderSource(std::string_view name);

}  // namespace fish::gl
