#include "file_util.h"

#include <fcntl.h>
#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "geom/error.h"

namespace fish::io {

std::string displayPath(const std::filesystem::path& path) {
  std::string s = path.string();
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return s;
}

bool errnoMeansCantCreate(int err) {
  switch (err) {
    case EACCES:
    case EPERM:
    case EROFS:
    case ENOENT:
    case ENOTDIR:
    case EISDIR:
    case ENAMETOOLONG:
    case ELOOP:
      return true;
    default:
      return false;
  }
}

bool isPrintableUtf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      if (c < 0x20 || c == 0x7f) return false;
      ++i;
      continue;
    }
    // Lead byte: the sequence length and the smallest code point it may encode (anything less is overlong).
    std::size_t n = 0;
    std::uint32_t cp = 0, min = 0;
    if ((c & 0xe0) == 0xc0) {
      n = 2, cp = c & 0x1f, min = 0x80;
    } else if ((c & 0xf0) == 0xe0) {
      n = 3, cp = c & 0x0f, min = 0x800;
    } else if ((c & 0xf8) == 0xf0) {
      n = 4, cp = c & 0x07, min = 0x10000;
    } else {
      return false;  // a continuation byte, or 0xf8..0xff
    }
    if (i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k) {
      const auto b = static_cast<unsigned char>(s[i + k]);
      if ((b & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (b & 0x3f);
    }
    if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return false;
    i += n;
  }
  return true;
}

std::string readFileLimited(const std::filesystem::path& path, std::uint64_t maxBytes, const PrefixCheck& checkPrefix) {
  const std::string name = displayPath(path);
  // O_NONBLOCK: opening a FIFO must not wait for a writer (it is refused below); no effect on regular files.
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    int err = errno;
    throw Error(ExitCode::NoInput, name + ": " + (err == ENOENT ? std::string("no such file")
                                                                : "cannot open: " + std::string(std::strerror(err))));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};

  struct stat st {};
  if (::fstat(fd, &st) != 0) throw Error(ExitCode::NoInput, name + ": cannot stat: " + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw Error(ExitCode::NoInput, name + ": is a folder, not a file");
  if (!S_ISREG(st.st_mode)) throw Error(ExitCode::NoInput, name + ": not a regular file");
  auto tooLarge = [&] {
    return Error(ExitCode::DataErr, name + ": file is larger than the limit of " + std::to_string(maxBytes) + " bytes");
  };
  if (static_cast<std::uint64_t>(st.st_size) > maxBytes) throw tooLarge();

  std::string out;
  std::size_t got = 0;
  auto readInto = [&](char* buf, std::size_t n) -> std::size_t {
    for (;;) {
      const ssize_t r = ::read(fd, buf, n);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) throw Error(ExitCode::NoInput, name + ": read failed: " + std::strerror(errno));
      return static_cast<std::size_t>(r);
    }
  };
  auto fill = [&] {
    while (got < out.size()) {
      const std::size_t n = readInto(out.data() + got, out.size() - got);
      if (n == 0) break;
      got += n;
    }
  };
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (checkPrefix) {
    // The first bytes decide before the rest is read (or its buffer allocated).
    out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(size, kPrefixBytes)));
    fill();
    checkPrefix(std::string_view(out.data(), got), size);
  }
  if (got == out.size()) {
    out.resize(static_cast<std::size_t>(std::max<std::uint64_t>(size, got)));
    fill();
  }
  if (got < out.size()) {
    out.resize(got);  // shorter than fstat said: it shrank meanwhile
    return out;
  }
  // The file may have grown since fstat: read on in small pieces (not into a doubled buffer), never past the limit.
  char more[4096];
  for (std::size_t n; (n = readInto(more, sizeof more)) > 0;) {
    if (static_cast<std::uint64_t>(out.size()) + n > maxBytes) throw tooLarge();
    out.append(more, n);
  }
  return out;
}

namespace fs = std::filesystem;

fs::path xdgBaseFolder(const char* xdgVariable, const fs::path& homeRelative) {
  if (const char* xdg = std::getenv(xdgVariable); xdg && *xdg && fs::path(xdg).is_absolute()) return fs::path(xdg);
  std::string home;
  if (const char* h = std::getenv("HOME"); h && *h) home = h;
  if (home.empty()) {
    std::vector<char> buf(16384);
    passwd pw{};
    passwd* found = nullptr;
    if (::getpwuid_r(::getuid(), &pw, buf.data(), buf.size(), &found) == 0 && found && found->pw_dir)
      home = found->pw_dir;
  }
  if (home.empty() || !fs::path(home).is_absolute())
    throw Error(ExitCode::CantCreate, std::string("neither ") + xdgVariable + " nor HOME is set");
  return fs::path(home) / homeRelative;
}

}  // namespace fish::io
