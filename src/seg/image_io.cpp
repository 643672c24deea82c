#include "image_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <system_error>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "geom/error.h"

namespace fish::seg {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void dataError(const std::string& what, const std::string& msg) {
  throw Error(ExitCode::DataErr, what + ": " + msg);
}

std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}
std::uint16_t be16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }
std::uint32_t le32(const std::uint8_t* p) {
  return (std::uint32_t{p[3]} << 24) | (std::uint32_t{p[2]} << 16) | (std::uint32_t{p[1]} << 8) | p[0];
}
std::uint16_t le16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[1] << 8) | p[0]); }

bool startsWith(std::span<const std::uint8_t> b, std::string_view magic) {
  return b.size() >= magic.size() && std::equal(magic.begin(), magic.end(), b.begin(),
                                                [](char c, std::uint8_t u) { return static_cast<std::uint8_t>(c) == u; });
}

// The orientation in an APP1 segment's payload (after its length): 1..8 from IFD0's Orientation tag (a SHORT), 1
// when that tag is missing or holds another value; 0 when the payload is not EXIF at all (an XMP APP1, say), so
// that a later APP1 may still be the EXIF one.
int exifOrientation(std::span<const std::uint8_t> p) {
  if (p.size() < 14 || !std::equal(p.begin(), p.begin() + 6, "Exif\0\0")) return 0;
  const std::span<const std::uint8_t> t = p.subspan(6);  // the TIFF structure; offsets are relative to it
  const bool le = t[0] == 'I' && t[1] == 'I';
  if (!le && !(t[0] == 'M' && t[1] == 'M')) return 0;
  auto u16 = [&](std::size_t o) { return le ? le16(&t[o]) : be16(&t[o]); };
  auto u32 = [&](std::size_t o) { return le ? le32(&t[o]) : be32(&t[o]); };
  if (u16(2) != 42) return 0;
  const std::uint64_t ifd = u32(4);
  if (ifd + 2 > t.size()) return 1;
  const std::size_t n = u16(ifd);
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint64_t e = ifd + 2 + 12 * std::uint64_t{k};
    if (e + 12 > t.size()) break;
    if (u16(e) != 0x0112) continue;
    const std::uint16_t v = u16(e + 8);
    return u16(e + 2) == 3 && u32(e + 4) == 1 && v >= 1 && v <= 8 ? v : 1;
  }
  return 1;
}

// Where a JPEG's marker walk ended.
enum class JpegEnd {
  Complete,  // at the end-of-image marker after at least one scan
  InHeader,  // the file ends among the marker segments before the first scan
  InScan,    // the file ends inside or after scan data (cut off, or only its end-of-image marker missing)
  NoScan,    // an end-of-image marker before any scan
  Corrupt,   // a segment length libjpeg refuses as well: left to the decoder to report
};

struct JpegWalk {
  ImageHeader header;
  JpegEnd end = JpegEnd::InHeader;
};

// Walks a JPEG's markers as libjpeg reads them: the segments up to the first start-of-frame strictly (anything
// libjpeg could read differently from us is refused: the size checked here must be the size decoded), then on
// through every scan to the end-of-image marker, skipping stray bytes between segments as libjpeg does. Reads the
// frame size, the EXIF orientation (first APP1 "Exif" before the first scan) and whether the data is complete:
// libjpeg decodes a file cut off inside its scan data without an error (the missing part grey, one warning that
// OpenCV 4.6 does not pass on), so completeness is checked here.
JpegWalk walkJpeg(std::span<const std::uint8_t> b, const std::string& what) {
  JpegWalk w;
  w.header.format = "jpeg";
  bool sof = false, scanned = false;
  int orientation = 0;
  auto done = [&](JpegEnd end) {
    if (!sof) dataError(what, "JPEG without a frame header (truncated or corrupt)");
    w.header.orientation = orientation == 0 ? 1 : orientation;
    w.end = end;
    return w;
  };
  std::size_t i = 2;
  for (;;) {
    if (i >= b.size()) return done(scanned ? JpegEnd::InScan : JpegEnd::InHeader);
    if (b[i] != 0xFF) {
      if (!sof) dataError(what, "corrupt JPEG header");
      while (i < b.size() && b[i] != 0xFF) ++i;  // libjpeg skips them (a "corrupt data" warning)
      continue;
    }
    if (i + 1 >= b.size()) return done(scanned ? JpegEnd::InScan : JpegEnd::InHeader);
    const std::uint8_t m = b[i + 1];
    if (m == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    // libjpeg skips FF 00 as garbage and then scans for the next FF; stepping over it by a length instead would put
    // this walk out of step with libjpeg, which could then find a larger frame header than the one checked here.
    if (m == 0x00) {
      if (!sof) dataError(what, "corrupt JPEG header");
      i += 2;
      continue;
    }
    if (m == 0xD9) {
      if (!sof) break;  // end before any frame header
      return done(scanned ? JpegEnd::Complete : JpegEnd::NoScan);
    }
    if (m == 0xD8 || (m >= 0xD0 && m <= 0xD7) || m == 0x01) {  // markers without a length
      i += 2;
      continue;
    }
    if (i + 4 > b.size()) return done(scanned ? JpegEnd::InScan : JpegEnd::InHeader);
    const std::size_t len = be16(&b[i + 2]);
    if (len < 2) {
      if (!sof) dataError(what, "corrupt JPEG header");
      return done(JpegEnd::Corrupt);
    }
    if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC && !sof) {
      if (i + 9 > b.size()) break;
      w.header.width = be16(&b[i + 7]);
      w.header.height = be16(&b[i + 5]);
      sof = true;
    }
    if (m == 0xE1 && orientation == 0 && !scanned && i + 2 + len <= b.size())
      orientation = exifOrientation(b.subspan(i + 4, len - 2));
    if (m == 0xDA) {
      if (!sof) break;  // scan data before any frame header
      scanned = true;
      i += 2 + len;
      // Entropy-coded data runs to the next marker that is neither a stuffed FF 00 nor a restart marker.
      for (;;) {
        if (i >= b.size()) return done(JpegEnd::InScan);
        const auto* p = static_cast<const std::uint8_t*>(std::memchr(&b[i], 0xFF, b.size() - i));
        if (p == nullptr) return done(JpegEnd::InScan);
        const std::size_t at = static_cast<std::size_t>(p - b.data());
        if (at + 1 >= b.size()) return done(JpegEnd::InScan);
        const std::uint8_t next = b[at + 1];
        if (next == 0x00 || (next >= 0xD0 && next <= 0xD7)) {
          i = at + 2;
        } else if (next == 0xFF) {
          i = at + 1;
        } else {
          i = at;
          break;
        }
      }
      continue;
    }
    i += 2 + len;
  }
  dataError(what, "JPEG without a frame header (truncated or corrupt)");
}

ImageHeader tiffHeader(std::span<const std::uint8_t> b, const std::string& what) {
  if (b.size() < 8) dataError(what, "truncated TIFF header");
  const bool le = b[0] == 'I';
  auto u16 = [&](std::size_t o) { return le ? le16(&b[o]) : be16(&b[o]); };
  auto u32 = [&](std::size_t o) { return le ? le32(&b[o]) : be32(&b[o]); };
  const std::size_t ifd = u32(4);
  if (ifd + 2 > b.size()) dataError(what, "truncated TIFF header");
  const std::size_t n = u16(ifd);
  std::int64_t w = -1, h = -1;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t e = ifd + 2 + 12 * k;
    if (e + 12 > b.size()) dataError(what, "truncated TIFF header");
    const std::uint16_t tag = u16(e), type = u16(e + 2);
    if (tag != 256 && tag != 257) continue;
    // Only what the TIFF spec allows (one SHORT or LONG in the entry itself): libtiff also reads other types (a
    // LONG8 from elsewhere in the file) and keeps the first of repeated tags, so anything else could give it a
    // larger size than the one checked here.
    if ((type != 3 && type != 4) || u32(e + 4) != 1) dataError(what, "TIFF image size field of an unsupported type");
    std::int64_t& dim = tag == 256 ? w : h;
    if (dim >= 0) dataError(what, "TIFF header with a repeated image size field");
    dim = type == 3 ? u16(e + 8) : u32(e + 8);
  }
  if (w < 0 || h < 0) dataError(what, "TIFF header without image size");
  if (w > INT32_MAX || h > INT32_MAX) dataError(what, "TIFF image size out of range");
  return {static_cast<int>(w), static_cast<int>(h), "tiff"};
}

ImageHeader webpHeader(std::span<const std::uint8_t> b, const std::string& what) {
  if (b.size() < 30) dataError(what, "truncated WebP header");
  if (std::equal(b.begin() + 12, b.begin() + 16, "VP8X")) {
    const int w = 1 + static_cast<int>(b[24] | (b[25] << 8) | (b[26] << 16));
    const int h = 1 + static_cast<int>(b[27] | (b[28] << 8) | (b[29] << 16));
    return {w, h, "webp"};
  }
  if (std::equal(b.begin() + 12, b.begin() + 16, "VP8L")) {
    const std::uint32_t bits = le32(&b[21]);
    return {static_cast<int>((bits & 0x3FFF) + 1), static_cast<int>(((bits >> 14) & 0x3FFF) + 1), "webp"};
  }
  if (std::equal(b.begin() + 12, b.begin() + 16, "VP8 ")) {
    return {le16(&b[26]) & 0x3FFF, le16(&b[28]) & 0x3FFF, "webp"};
  }
  dataError(what, "unsupported WebP variant");
}

ImageHeader pnmHeader(std::span<const std::uint8_t> b, const std::string& what) {
  // "P6 <w> <h> ..." with optional comments.
  std::size_t i = 2;
  long vals[2] = {0, 0};
  for (long& v : vals) {
    while (i < b.size()) {
      if (b[i] == '#') {  // a comment ends at CR or LF, as in OpenCV's PNM reader
        while (i < b.size() && b[i] != '\n' && b[i] != '\r') ++i;
      } else if (std::isspace(b[i])) {
        ++i;
      } else {
        break;
      }
    }
    if (i >= b.size() || !std::isdigit(b[i])) dataError(what, "corrupt PNM header");
    while (i < b.size() && std::isdigit(b[i])) {
      v = v * 10 + (b[i++] - '0');
      if (v > INT32_MAX) dataError(what, "PNM image size out of range");
    }
  }
  return {static_cast<int>(vals[0]), static_cast<int>(vals[1]), "pnm"};
}

// Walks a PNG's chunk list up to IEND. A truncated file is refused here with a clear message rather than handed to
// libpng, whose default error handler (used by OpenCV 4.6) also prints its own "libpng error" line to stderr.
void checkPngChunks(std::span<const std::uint8_t> b, const std::string& what) {
  std::size_t i = 8;
  while (i + 12 <= b.size()) {
    const std::uint64_t len = be32(&b[i]);
    const bool iend = std::equal(b.begin() + static_cast<std::ptrdiff_t>(i) + 4,
                                 b.begin() + static_cast<std::ptrdiff_t>(i) + 8, "IEND");
    if (i + 12 + len > b.size()) break;
    if (iend) return;
    i += 12 + len;
  }
  dataError(what, "cannot decode png image (truncated file)");
}

// Keeps what the decoders print themselves off stderr while it lives: libpng's default error handler (used by
// OpenCV 4.6) writes "libpng error: ..." and OpenCV's imdecode "imdecode_(''): can't read data: ..." before we
// throw our own one-line message, which would break the CLI's one-line error contract. File descriptor 2 points at
// /dev/null meanwhile; decodes are serialised so that two of them never save each other's redirection.
class QuietStderr {
 public:
  QuietStderr() : m_lock(mutex()) {
    std::fflush(stderr);
    std::cerr.flush();
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (null < 0) return;
    m_saved = ::fcntl(2, F_DUPFD_CLOEXEC, 3);
    if (m_saved >= 0) ::dup2(null, 2);
    ::close(null);
  }
  ~QuietStderr() {
    if (m_saved < 0) return;
    std::fflush(stderr);
    ::dup2(m_saved, 2);
    ::close(m_saved);
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> m_lock;
  int m_saved = -1;
};

// The size limits of seg/image_io.h on a header (before anything is allocated).
void checkLimits(const ImageHeader& h, const std::string& what) {
  if (h.width <= 0 || h.height <= 0) dataError(what, "image has no pixels");
  const std::uint64_t px = static_cast<std::uint64_t>(h.width) * static_cast<std::uint64_t>(h.height);
  const std::string size = std::to_string(h.width) + "x" + std::to_string(h.height);
  if (px > kMaxPhotoPixels)
    dataError(what, size + " image is larger than the " + std::to_string(kMaxPhotoPixels / 1000000) +
                        " megapixel limit");
  if (h.width > kMaxImageSide || h.height > kMaxImageSide)
    dataError(what, size + " image is " + (h.width > kMaxImageSide ? "wider" : "taller") + " than the limit of " +
                        std::to_string(kMaxImageSide) + " pixels per side");
}

// The stored image turned into the displayed one (EXIF orientation 2..8: mirror, rotate, or both).
void applyOrientation(cv::Mat& m, int orientation) {
  if (orientation <= 1 || orientation > 8) return;
  if (orientation >= 5) cv::transpose(m, m);
  switch (orientation) {
    case 2:  // mirrored left-right
    case 6:  // rotated 90 degrees clockwise for display (transposed, then mirrored)
      cv::flip(m, m, 1);
      break;
    case 3:  // rotated 180 degrees
    case 7:  // transverse
      cv::flip(m, m, -1);
      break;
    case 4:  // mirrored top-bottom
    case 8:  // rotated 90 degrees counter-clockwise for display
      cv::flip(m, m, 0);
      break;
    default:  // 5: transposed only
      break;
  }
}

cv::Mat decodeChecked(std::span<const std::uint8_t> bytes, const std::string& what, int flags) {
  ImageHeader h;
  JpegEnd jpegEnd = JpegEnd::Complete;
  if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) {
    const JpegWalk walk = walkJpeg(bytes, what);
    h = walk.header;
    jpegEnd = walk.end;
  } else {
    h = readImageHeader(bytes, what);
  }
  checkLimits(h, what);
  switch (jpegEnd) {
    case JpegEnd::InHeader:
      dataError(what, "truncated JPEG (the file ends before its image data)");
    case JpegEnd::InScan:
      dataError(what, "truncated JPEG (the file ends inside its image data, without the end-of-image marker)");
    case JpegEnd::NoScan:
      dataError(what, "JPEG without image data (truncated or corrupt)");
    default:
      break;
  }
  if (h.format == "png") checkPngChunks(bytes, what);
  // OpenCV picks its decoder by signature and tries DICOM (GDCM) before all but BMP: "DICM" at byte 128 makes it
  // hand any of these formats to GDCM, which aborts the process on a malformed file (an assert, found by fuzzing).
  if (bytes.size() >= 132 && std::equal(bytes.begin() + 128, bytes.begin() + 132, "DICM"))
    dataError(what, "has a DICOM signature at byte 128; not decoded as " + h.format);
  // OpenCV 4.6 reports an OS/2 1.x bitmap's own type as 1-channel, so IMREAD_UNCHANGED turns a colour one grey (a
  // red scribble stroke would vanish); such a bitmap has no alpha, so colour loses nothing.
  if (flags == cv::IMREAD_UNCHANGED && h.format == "bmp" && bytes.size() >= 18 && le32(&bytes[14]) == 12)
    flags = cv::IMREAD_COLOR;
  cv::Mat m;
  try {
    const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8U, const_cast<std::uint8_t*>(bytes.data()));
    const QuietStderr quiet;
    // The orientation is ours to apply (below, for every kind of image alike): OpenCV applies its own reading of
    // it for some flags only, and the size it decodes must be the stored size checked above.
    m = cv::imdecode(buf, flags | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    // The system refused the memory (the image itself was within the limits, checked on its header above).
    if (e.code == cv::Error::StsNoMem)
      throw Error(ExitCode::OsErr, what + ": out of memory while decoding the " + h.format + " image");
    dataError(what, std::string("cannot decode ") + h.format + " image (" + e.err + ")");
  }
  if (m.empty()) dataError(what, "cannot decode " + h.format + " image (truncated or corrupt)");
  if (m.cols != h.width || m.rows != h.height) dataError(what, "decoded size differs from the header");
  applyOrientation(m, h.orientation);
  return m;
}

std::string describe(const fs::path& p) { return p.string(); }

}  // namespace

namespace {
// The format a file's first bytes announce, or nullptr for none we decode.
const char* signatureFormat(std::span<const std::uint8_t> b) {
  if (startsWith(b, "\x89PNG\r\n\x1a\n")) return "png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "jpeg";
  if (startsWith(b, "BM")) return "bmp";
  if (startsWith(b, "II*\0") || startsWith(b, std::string_view("MM\0*", 4))) return "tiff";
  if (startsWith(b, "RIFF") && b.size() >= 16 && std::equal(b.begin() + 8, b.begin() + 12, "WEBP")) return "webp";
  if (b.size() >= 2 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') return "pnm";
  return nullptr;
}
[[noreturn]] void notAnImage(const std::string& what) {
  dataError(what, "not an image in a supported format (PNG, JPEG, BMP, TIFF, WebP, PNM)");
}
}  // namespace

ImageHeader readImageHeader(std::span<const std::uint8_t> b, const std::string& what) {
  if (b.empty()) dataError(what, "empty file");
  if (signatureFormat(b) == nullptr) notAnImage(what);
  if (startsWith(b, "\x89PNG\r\n\x1a\n")) {
    if (b.size() < 24 || !std::equal(b.begin() + 12, b.begin() + 16, "IHDR")) dataError(what, "truncated PNG header");
    const std::uint32_t w = be32(&b[16]), h = be32(&b[20]);
    if (w > INT32_MAX || h > INT32_MAX) dataError(what, "PNG image size out of range");
    return {static_cast<int>(w), static_cast<int>(h), "png"};
  }
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return walkJpeg(b, what).header;
  if (startsWith(b, "BM")) {
    // The DIB header's size says which layout follows, as in OpenCV's reader: 12 bytes is OS/2 1.x's
    // BITMAPCOREHEADER (unsigned 16-bit width and height), 36 or more BITMAPINFOHEADER and its successors (signed
    // 32-bit; a negative height is a top-down image). OpenCV decodes no other size.
    if (b.size() < 18) dataError(what, "truncated BMP header");
    const std::uint32_t dib = le32(&b[14]);
    if (dib == 12) {
      if (b.size() < 22) dataError(what, "truncated BMP header");
      return {le16(&b[18]), le16(&b[20]), "bmp"};
    }
    if (dib < 36)
      dataError(what, "unsupported BMP variant (a " + std::to_string(dib) +
                          "-byte DIB header; readable are 12 bytes, OS/2 1.x, and 36 or more, Windows)");
    if (b.size() < 26) dataError(what, "truncated BMP header");
    const std::int32_t w = static_cast<std::int32_t>(le32(&b[18]));
    const std::int32_t h = static_cast<std::int32_t>(le32(&b[22]));
    if (w <= 0 || h == 0 || h == INT32_MIN) dataError(what, "BMP image size out of range");
    return {w, h < 0 ? -h : h, "bmp"};
  }
  if (startsWith(b, "II*\0") || startsWith(b, std::string_view("MM\0*", 4))) return tiffHeader(b, what);
  if (startsWith(b, "RIFF") && b.size() >= 16 && std::equal(b.begin() + 8, b.begin() + 12, "WEBP"))
    return webpHeader(b, what);
  if (b.size() >= 2 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') return pnmHeader(b, what);
  notAnImage(what);
}

namespace {

// Opens a regular file for reading; its size in `size`.
std::ifstream openRegular(const fs::path& path, std::uint64_t maxBytes, std::uint64_t& size) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory)
    throw Error(ExitCode::NoInput, describe(path) + ": cannot read: " + ec.message());  // a link loop, EACCES
  if (ec || !fs::exists(st)) throw Error(ExitCode::NoInput, describe(path) + ": no such file");
  if (!fs::is_regular_file(st)) throw Error(ExitCode::NoInput, describe(path) + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ExitCode::NoInput, describe(path) + ": cannot open for reading");
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  if (end < 0) throw Error(ExitCode::NoInput, describe(path) + ": cannot read");
  if (end == 0) throw Error(ExitCode::DataErr, describe(path) + ": empty file");
  size = static_cast<std::uint64_t>(end);
  if (size > maxBytes)
    throw Error(ExitCode::DataErr, describe(path) + ": file is larger than the limit of " +
                                       (maxBytes % (1 << 20) == 0 ? std::to_string(maxBytes >> 20) + " MiB"
                                                                  : std::to_string(maxBytes) + " bytes") +
                                       " for an image");
  in.seekg(0);
  return in;
}

void readInto(std::ifstream& in, std::uint8_t* out, std::uint64_t n, const fs::path& path) {
  if (!in.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n)))
    throw Error(ExitCode::NoInput, describe(path) + ": read error");
}

constexpr std::size_t k_imagePrefixBytes = 64 << 10;

}  // namespace

std::vector<std::uint8_t> readFileBytes(const fs::path& path, std::uint64_t maxBytes) {
  std::uint64_t size = 0;
  std::ifstream in = openRegular(path, maxBytes, size);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  readInto(in, bytes.data(), size, path);
  return bytes;
}

std::vector<std::uint8_t> readImageFile(const fs::path& path) {
  std::uint64_t size = 0;
  std::ifstream in = openRegular(path, kMaxImageFileBytes, size);
  const std::size_t head = static_cast<std::size_t>(std::min<std::uint64_t>(size, k_imagePrefixBytes));
  std::vector<std::uint8_t> bytes(head);
  readInto(in, bytes.data(), head, path);
  if (head < size) {
    // The header decides before the rest is read: a file that is no image (readImageHeader's signature check) or
    // states a size over the limits is refused now. A header that runs past the prefix (JPEG segments can) is
    // checked on the whole file by the decoder instead.
    const std::string what = describe(path);
    if (signatureFormat(bytes) == nullptr) notAnImage(what);
    std::optional<ImageHeader> h;
    try {
      h = readImageHeader(bytes, what);
    } catch (const Error&) {
    }
    if (h) checkLimits(*h, what);
    bytes.resize(static_cast<std::size_t>(size));
    readInto(in, bytes.data() + head, size - head, path);
  }
  return bytes;
}

std::optional<ImageHeader> peekImageHeader(const fs::path& path) {
  try {
    std::uint64_t size = 0;
    std::ifstream in = openRegular(path, kMaxImageFileBytes, size);
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(std::min<std::uint64_t>(size, k_imagePrefixBytes)));
    readInto(in, bytes.data(), bytes.size(), path);
    return readImageHeader(bytes, describe(path));
  } catch (const Error&) {
    return std::nullopt;
  }
}

Image decodePhoto(std::span<const std::uint8_t> bytes, const std::string& what) {
  cv::Mat bgr = decodeChecked(bytes, what, cv::IMREAD_COLOR);  // 8-bit, 3 channels, alpha dropped
  Image out(bgr.cols, bgr.rows, 3);
  cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, out.pixels.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return out;
}

Image loadPhoto(const fs::path& path) { return decodePhoto(readImageFile(path), describe(path)); }

LabelMap decodeScribble(std::span<const std::uint8_t> bytes, const std::string& what, int expectWidth,
                        int expectHeight) {
  cv::Mat m = decodeChecked(bytes, what, cv::IMREAD_UNCHANGED);
  if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 1.0 / 257.0);
  if (m.depth() != CV_8U) dataError(what, "scribble must be an 8- or 16-bit image");
  if (m.cols != expectWidth || m.rows != expectHeight) {
    std::string msg = "scribble is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) + " but the photo is " +
                      std::to_string(expectWidth) + "x" + std::to_string(expectHeight);
    // The size of a rotated photo as stored: scribbles follow the photo as it is displayed.
    if (m.cols == expectHeight && m.rows == expectWidth)
      msg += " as displayed (EXIF orientation applied; draw scribbles on the photo as image viewers show it)";
    dataError(what, msg);
  }
  LabelMap out(m.cols, m.rows);
  const int ch = m.channels();
  if (ch != 1 && ch != 3 && ch != 4) dataError(what, "unsupported channel count");
  if (ch == 1) return out;  // grey has neither red nor blue: all unmarked
  for (int y = 0; y < m.rows; ++y) {
    const std::uint8_t* row = m.ptr<std::uint8_t>(y);
    for (int x = 0; x < m.cols; ++x) {
      const std::uint8_t* p = row + x * ch;
      const int b = p[0], g = p[1], r = p[2];
      if (ch == 4 && p[3] == 0) continue;
      if (r >= 200 && g <= 80 && b <= 80) out.set(x, y, Label::Foreground);
      else if (b >= 200 && r <= 80 && g <= 80) out.set(x, y, Label::Background);
    }
  }
  return out;
}

LabelMap loadScribble(const fs::path& path, int expectWidth, int expectHeight) {
  return decodeScribble(readImageFile(path), describe(path), expectWidth, expectHeight);
}

namespace {
std::vector<std::uint8_t> encode(const cv::Mat& m) {
  std::vector<std::uint8_t> out;
  try {
    if (!cv::imencode(".png", m, out)) throw Error(ExitCode::Software, "PNG encoding failed");
  } catch (const cv::Exception& e) {
    throw Error(ExitCode::Software, std::string("PNG encoding failed: ") + e.err);
  }
  return out;
}
}  // namespace

std::vector<std::uint8_t> encodeScribble(const LabelMap& labels) {
  cv::Mat m(labels.height, labels.width, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  for (int y = 0; y < labels.height; ++y)
    for (int x = 0; x < labels.width; ++x) {
      const Label l = labels.at(x, y);
      if (l == Label::Foreground) m.at<cv::Vec4b>(y, x) = {0, 0, 255, 255};
      else if (l == Label::Background) m.at<cv::Vec4b>(y, x) = {255, 0, 0, 255};
    }
  return encode(m);
}

std::vector<std::uint8_t> encodePng(const Image& image) {
  if (image.channels != 3 && image.channels != 4) throw Error(ExitCode::Software, "encodePng: need 3 or 4 channels");
  const int type = image.channels == 3 ? CV_8UC3 : CV_8UC4;
  const cv::Mat src(image.height, image.width, type, const_cast<std::uint8_t*>(image.pixels.data()));
  cv::Mat bgr;
  cv::cvtColor(src, bgr, image.channels == 3 ? cv::COLOR_RGB2BGR : cv::COLOR_RGBA2BGRA);
  return encode(bgr);
}

std::vector<std::uint8_t> encodePng(const Mask& mask) {
  const cv::Mat m(mask.height, mask.width, CV_8UC1, const_cast<std::uint8_t*>(mask.data.data()));
  return encode(m);
}

Image decodePng(std::span<const std::uint8_t> bytes, const std::string& what) {
  cv::Mat m = decodeChecked(bytes, what, cv::IMREAD_UNCHANGED);
  if (m.depth() != CV_8U) m.convertTo(m, CV_8U, 1.0 / 257.0);
  if (m.channels() == 1) cv::cvtColor(m, m, cv::COLOR_GRAY2BGR);
  const int ch = m.channels();
  if (ch != 3 && ch != 4) dataError(what, "unsupported channel count");
  Image out(m.cols, m.rows, ch);
  cv::Mat dst(m.rows, m.cols, ch == 3 ? CV_8UC3 : CV_8UC4, out.pixels.data());
  cv::cvtColor(m, dst, ch == 3 ? cv::COLOR_BGR2RGB : cv::COLOR_BGRA2RGBA);
  return out;
}

Mask decodeMask(std::span<const std::uint8_t> bytes, const std::string& what) {
  cv::Mat m = decodeChecked(bytes, what, cv::IMREAD_GRAYSCALE);
  Mask out(m.cols, m.rows);
  for (int y = 0; y < m.rows; ++y) {
    const std::uint8_t* row = m.ptr<std::uint8_t>(y);
    for (int x = 0; x < m.cols; ++x) out.set(x, y, row[x] > 127);
  }
  return out;
}

Mask loadMask(const fs::path& path) { return decodeMask(readImageFile(path), describe(path)); }

}  // namespace fish::seg
