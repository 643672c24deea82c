// The one translation unit that compiles tinygltf's implementation. Its configuration macros (no stb_image, no
// stb_image_write, no external images, no filesystem access) are compile definitions of fish_io, so every source
// that includes tiny_gltf.h sees the same class layout and default callbacks.
//
// We compile it ourselves instead of linking Debian's libtinygltf.so: that library is built with stb_image decoding
// and direct file access enabled, the two things the model loader must not use (issue 5, "Loading models safely"),
// and a fuzz target needs the implementation compiled into itself for coverage.
//
// Workaround: tinygltf 2.7.0 with TINYGLTF_NO_FS still compiles its file writers (std::ofstream) but then does not
// include <fstream> itself. We never call them (models are written through writeFileAtomic).
#include <fstream>

#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
