#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include "geom/error.h"
#include "support/test_images.h"
#include "support/test_support.h"
#include "seg/image_io.h"

using namespace fish;
namespace fs = std::filesystem;

namespace {

using test::expectError;

std::vector<std::uint8_t> pngHeaderOnly(std::uint32_t w, std::uint32_t h) {
  std::vector<std::uint8_t> b = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
  for (std::uint32_t v : {w, h})
    for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<std::uint8_t>(v >> s));
  b.insert(b.end(), {8, 2, 0, 0, 0, 0, 0, 0, 0});
  return b;
}

Image gradient(int w, int h) {
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.at(x, y);
      p[0] = static_cast<std::uint8_t>(x * 7);
      p[1] = static_cast<std::uint8_t>(y * 11);
      p[2] = static_cast<std::uint8_t>(x * y);
    }
  return img;
}

TEST(ImageIo, PngRoundTripKeepsRgbOrder) {
  const Image img = gradient(33, 17);
  const auto png = seg::encodePng(img);
  const seg::ImageHeader h = seg::readImageHeader(png, "t");
  EXPECT_EQ(h.width, 33);
  EXPECT_EQ(h.height, 17);
  EXPECT_EQ(h.format, "png");
  EXPECT_EQ(seg::decodePhoto(png, "t"), img);
  EXPECT_EQ(seg::decodePng(png, "t"), img);
}

TEST(ImageIo, MaskAndRgbaRoundTrip) {
  Mask m(9, 7);
  m.set(2, 3, true);
  m.set(8, 6, true);
  EXPECT_EQ(seg::decodeMask(seg::encodePng(m), "m"), m);
  Image rgba(5, 4, 4, 0);
  rgba.at(1, 2)[0] = 200;
  rgba.at(1, 2)[3] = 255;
  EXPECT_EQ(seg::decodePng(seg::encodePng(rgba), "t"), rgba);
}

TEST(ImageIo, HugeHeaderIsRefusedBeforeDecoding) {
  // 10000 x 6000 = 60 megapixels claimed by a 33-byte file: refused from the header alone.
  expectError([] { seg::decodePhoto(pngHeaderOnly(10000, 6000), "big.png"); }, ExitCode::DataErr, "megapixel");
  expectError([] { seg::decodePhoto(pngHeaderOnly(0x7fffffff, 0x7fffffff), "big.png"); }, ExitCode::DataErr,
              "megapixel");
}

TEST(ImageIo, BadBytesGiveClearErrors) {
  expectError([] { seg::decodePhoto(std::vector<std::uint8_t>{}, "e.png"); }, ExitCode::DataErr, "empty");
  const std::string text = "hello, this is not an image";
  expectError([&] { seg::decodePhoto({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}, "t.txt"); },
              ExitCode::DataErr, "not an image");
  auto png = seg::encodePng(gradient(40, 30));
  png.resize(png.size() / 2);
  expectError([&] { seg::decodePhoto(png, "cut.png"); }, ExitCode::DataErr, "cannot decode");
  expectError([] { seg::decodePhoto(pngHeaderOnly(40, 30), "hdr.png"); }, ExitCode::DataErr, "cannot decode");
  const std::vector<std::uint8_t> jpegStart = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x10};
  expectError([&] { seg::decodePhoto(jpegStart, "a.jpg"); }, ExitCode::DataErr, "JPEG");
}

TEST(ImageIo, FilesMissingEmptyOrFolders) {
  const fs::path dir = fs::temp_directory_path() / "fish_image_io_test";
  fs::create_directories(dir);
  expectError([&] { seg::loadPhoto(dir / "missing.png"); }, ExitCode::NoInput, "no such file");
  expectError([&] { seg::loadPhoto(dir); }, ExitCode::NoInput, "not a regular file");
  { std::ofstream(dir / "empty.png"); }
  expectError([&] { seg::loadPhoto(dir / "empty.png"); }, ExitCode::DataErr, "empty");
  fs::remove_all(dir);
}

TEST(ImageIo, ScribbleColourThresholds) {
  // Columns: red (fg), the fg limit, just outside it, blue (bg), the bg limit, transparent red, grey, white.
  Image rgba(8, 1, 4, 255);
  const std::uint8_t cols[8][4] = {{255, 0, 0, 255},   {200, 80, 80, 255},  {199, 0, 0, 255},    {0, 0, 255, 255},
                                   {80, 80, 200, 255}, {255, 0, 0, 0},      {128, 128, 128, 255}, {255, 255, 255, 255}};
  for (int x = 0; x < 8; ++x)
    for (int c = 0; c < 4; ++c) rgba.at(x, 0)[c] = cols[x][c];
  const LabelMap l = seg::decodeScribble(seg::encodePng(rgba), "s", 8, 1);
  const Label expected[8] = {Label::Foreground, Label::Foreground, Label::Unmarked, Label::Background,
                             Label::Background, Label::Unmarked,   Label::Unmarked, Label::Unmarked};
  for (int x = 0; x < 8; ++x) EXPECT_EQ(l.at(x, 0), expected[x]) << "column " << x;
  // RGB scribbles (no alpha) are read the same way.
  Image rgb(2, 1, 3, 0);
  rgb.at(0, 0)[0] = 255;
  rgb.at(1, 0)[2] = 255;
  const LabelMap l2 = seg::decodeScribble(seg::encodePng(rgb), "s", 2, 1);
  EXPECT_EQ(l2.at(0, 0), Label::Foreground);
  EXPECT_EQ(l2.at(1, 0), Label::Background);
}

TEST(ImageIo, ScribbleOfAnotherSizeIsRefused) {
  expectError([] { seg::decodeScribble(seg::encodePng(gradient(10, 10)), "s.png", 11, 10); }, ExitCode::DataErr,
              "but the photo is 11x10");
}

TEST(ImageIo, ScribbleEncodeDecodeRoundTrip) {
  LabelMap l(6, 5);
  l.set(1, 1, Label::Foreground);
  l.set(4, 3, Label::Background);
  EXPECT_EQ(seg::decodeScribble(seg::encodeScribble(l), "s", 6, 5), l);
}

std::span<const std::uint8_t> bytesOf(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Mean absolute difference per channel value of two images of the same size (JPEG is lossy).
double meanDifference(const Image& a, const Image& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  if (a.pixels.size() != b.pixels.size() || a.pixels.empty()) return 255.0;
  double sum = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) sum += std::abs(int(a.pixels[i]) - int(b.pixels[i]));
  return sum / static_cast<double>(a.pixels.size());
}

// ---- EXIF orientation (issue 8, class 3) ----

class ExifOrientation : public ::testing::TestWithParam<std::tuple<int, bool>> {};

// Each orientation decodes to what a viewer shows: exactly the untagged file's pixels (same scan data) moved as the
// EXIF definition says, and close to the known picture moved the same way (and not to any other orientation of it).
TEST_P(ExifOrientation, PhotoIsDecodedAsDisplayed) {
  const auto [o, bigEndian] = GetParam();
  const Image picture = test::asymmetricPicture(40, 24);
  const std::string plain = test::encodeJpeg(picture);
  const std::string tagged = test::withExifOrientation(plain, o, bigEndian);
  const seg::ImageHeader h = seg::readImageHeader(bytesOf(tagged), "t.jpg");
  EXPECT_EQ(h.orientation, o);
  EXPECT_EQ(h.width, 40);  // the stored size
  EXPECT_EQ(h.height, 24);
  EXPECT_EQ(h.displayWidth(), o >= 5 ? 24 : 40);
  EXPECT_EQ(h.displayHeight(), o >= 5 ? 40 : 24);

  const Image stored = seg::decodePhoto(bytesOf(plain), "plain.jpg");
  const Image shown = seg::decodePhoto(bytesOf(tagged), "t.jpg");
  EXPECT_EQ(shown, test::displayedImage(stored, o));
  const double own = meanDifference(shown, test::displayedImage(picture, o));
  EXPECT_LT(own, 6.0);
  for (int other = 1; other <= 8; ++other) {
    const Image wrong = test::displayedImage(picture, other);
    if (other == o || wrong.width != shown.width) continue;
    EXPECT_GT(meanDifference(shown, wrong), own + 10.0) << "orientation " << other << " looks the same";
  }
}

// Masks (fit targets) and scribbles follow the same rule: the displayed frame.
TEST_P(ExifOrientation, MasksAndScribblesAreDecodedAsDisplayed) {
  const auto [o, bigEndian] = GetParam();
  Image picture(30, 20, 3, 0);
  for (int y = 2; y < 9; ++y)
    for (int x = 3; x < 12; ++x) picture.at(x, y)[0] = 255;  // a red block near the top-left corner, as stored
  const std::string tagged = test::withExifOrientation(test::encodeJpeg(picture, 100), o, bigEndian);
  const Image shown = test::displayedImage(picture, o);
  const Mask mask = seg::decodeMask(bytesOf(tagged), "m.jpg");
  const LabelMap labels = seg::decodeScribble(bytesOf(tagged), "s.jpg", shown.width, shown.height);
  ASSERT_EQ(mask.width, shown.width);
  ASSERT_EQ(mask.height, shown.height);
  int agree = 0, marked = 0;
  for (int y = 0; y < shown.height; ++y)
    for (int x = 0; x < shown.width; ++x) {
      const bool red = shown.at(x, y)[0] > 127;
      // Grey of pure red is 76: not inside for the mask; the block's interior is foreground for the scribble.
      EXPECT_FALSE(mask.at(x, y));
      marked += labels.at(x, y) == Label::Foreground;
      agree += (labels.at(x, y) == Label::Foreground) == red;
    }
  EXPECT_GE(marked, 40);
  EXPECT_GE(agree, shown.width * shown.height - 40);  // JPEG blurs the block's edge by a pixel or so
}

INSTANTIATE_TEST_SUITE_P(AllEight, ExifOrientation,
                         ::testing::Combine(::testing::Range(1, 9), ::testing::Bool()),
                         [](const ::testing::TestParamInfo<std::tuple<int, bool>>& info) {
                           return "Orientation" + std::to_string(std::get<0>(info.param)) +
                                  (std::get<1>(info.param) ? "BigEndian" : "LittleEndian");
                         });

TEST(ImageIo, MalformedOrNonExifApp1MeansNoRotation) {
  const Image picture = test::asymmetricPicture(16, 8);
  const std::string plain = test::encodeJpeg(picture);
  const Image stored = seg::decodePhoto(bytesOf(plain), "p.jpg");
  // Orientation 0 and 9 are not EXIF orientations; an XMP APP1 is no EXIF; an IFD offset past the segment.
  std::vector<std::string> files = {test::withExifOrientation(plain, 0), test::withExifOrientation(plain, 9)};
  {
    std::string xmp = "http://ns.adobe.com/xap/1.0/" + std::string(1, '\x00') + "<x/>";
    std::string app1 = "\xff\xe1";
    app1 += static_cast<char>((xmp.size() + 2) >> 8);
    app1 += static_cast<char>((xmp.size() + 2) & 0xff);
    files.push_back(plain.substr(0, 2) + app1 + xmp + plain.substr(2));
    std::string far = test::withExifOrientation(plain, 6);
    far[2 + 4 + 6 + 4] = '\x7f';  // IFD0 offset byte 0 of the little-endian u32
    far[2 + 4 + 6 + 7] = '\x7f';
    files.push_back(far);
  }
  for (const std::string& f : files) {
    EXPECT_EQ(seg::readImageHeader(bytesOf(f), "x.jpg").orientation, 1);
    EXPECT_EQ(seg::decodePhoto(bytesOf(f), "x.jpg"), stored);
  }
  // An EXIF segment after an XMP one still counts (the first EXIF APP1 before the scan decides).
  const std::string exifSegment = test::withExifOrientation(plain, 3).substr(2, 4 + 6 + 8 + 2 + 12 + 4);
  std::string both = files[2];
  const std::size_t afterXmp = both.find("\xff\xe0");  // the encoder's JFIF APP0, which now follows the XMP APP1
  ASSERT_NE(afterXmp, std::string::npos);
  both.insert(afterXmp, exifSegment);
  EXPECT_EQ(seg::readImageHeader(bytesOf(both), "x.jpg").orientation, 3);
}

TEST(ImageIo, ScribbleInTheStoredFrameOfARotatedPhotoIsRefused) {
  // A 40x24 photo tagged 6 is shown 24x40; a scribble drawn on the stored 40x24 frame says so.
  expectError([] { seg::decodeScribble(seg::encodePng(gradient(40, 24)), "s.png", 24, 40); }, ExitCode::DataErr,
              {"scribble is 40x24 but the photo is 24x40 as displayed", "EXIF orientation"});
  // Another size mismatch does not mention EXIF.
  try {
    seg::decodeScribble(seg::encodePng(gradient(40, 24)), "s.png", 41, 24);
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find("EXIF"), std::string::npos) << e.what();
  }
}

// ---- truncated JPEG (class 4) ----

TEST(ImageIo, JpegCutAnywhereIsRefusedAsTruncated) {
  for (const std::vector<int>& options :
       {std::vector<int>{}, {cv::IMWRITE_JPEG_PROGRESSIVE, 1}, {cv::IMWRITE_JPEG_RST_INTERVAL, 1}}) {
    const std::string jpeg = test::encodeJpeg(test::asymmetricPicture(64, 48), 90, options);
    ASSERT_EQ(jpeg.substr(jpeg.size() - 2), "\xff\xd9");
    EXPECT_EQ(seg::decodePhoto(bytesOf(jpeg), "whole.jpg").width, 64);
    const std::size_t sos = jpeg.find("\xff\xda");
    ASSERT_NE(sos, std::string::npos);
    // Every cut from inside the first scan header to the last byte before the end marker.
    int refused = 0;
    for (std::size_t cut = sos + 4; cut < jpeg.size(); cut += 7) {
      SCOPED_TRACE("cut at " + std::to_string(cut) + " of " + std::to_string(jpeg.size()));
      expectError([&] { seg::decodePhoto(bytesOf(jpeg.substr(0, cut)), "cut.jpg"); }, ExitCode::DataErr,
                  "truncated JPEG");
      ++refused;
    }
    EXPECT_GT(refused, 20);
    expectError([&] { seg::decodePhoto(bytesOf(jpeg.substr(0, jpeg.size() - 2)), "noeoi.jpg"); }, ExitCode::DataErr,
                "truncated JPEG (the file ends inside its image data, without the end-of-image marker)");
    expectError([&] { seg::decodePhoto(bytesOf(jpeg.substr(0, jpeg.size() - 1)), "half.jpg"); }, ExitCode::DataErr,
                "truncated JPEG");
    // Cut among the tables before the first scan.
    expectError([&] { seg::decodePhoto(bytesOf(jpeg.substr(0, sos - 3)), "tables.jpg"); }, ExitCode::DataErr,
                "truncated JPEG (the file ends before its image data)");
    // Bytes after the end marker (some cameras write them) are not a truncation.
    EXPECT_EQ(seg::decodePhoto(bytesOf(jpeg + std::string(100, 'U')), "tail.jpg"),
              seg::decodePhoto(bytesOf(jpeg), "whole.jpg"));
  }
}

TEST(ImageIo, JpegWithoutScanIsRefused) {
  const std::string jpeg = test::encodeJpeg(test::asymmetricPicture(16, 16));
  const std::size_t sos = jpeg.find("\xff\xda");
  expectError([&] { seg::decodePhoto(bytesOf(jpeg.substr(0, sos) + "\xff\xd9"), "noscan.jpg"); }, ExitCode::DataErr,
              "JPEG without image data");
  // The cut copies are refused as scribbles and masks too.
  expectError([&] { seg::decodeMask(bytesOf(jpeg.substr(0, jpeg.size() / 2)), "m.jpg"); }, ExitCode::DataErr,
              "truncated JPEG");
  expectError([&] { seg::decodeScribble(bytesOf(jpeg.substr(0, jpeg.size() / 2)), "s.jpg", 16, 16); },
              ExitCode::DataErr, "truncated JPEG");
}

// ---- sizes (classes 10, 11) ----

TEST(ImageIo, SidesOverTheGlLimitAreRefusedFromTheHeader) {
  expectError([] { seg::decodePhoto(bytesOf(test::pngHeaderClaiming(16385, 8)), "w.png"); }, ExitCode::DataErr,
              "16385x8 image is wider than the limit of 16384 pixels per side");
  expectError([] { seg::decodePhoto(bytesOf(test::pngHeaderClaiming(8, 16385)), "t.png"); }, ExitCode::DataErr,
              "8x16385 image is taller than the limit of 16384 pixels per side");
  // Strips within 50 megapixels, in every format with a header reader.
  expectError([] { seg::decodePhoto(bytesOf(test::pngHeaderClaiming(50'000'000, 1)), "s.png"); }, ExitCode::DataErr,
              "50000000x1 image is wider than the limit of 16384 pixels per side");
  expectError([] { seg::decodePhoto(bytesOf(test::bmpHeaderClaiming(10'000'000, 5)), "s.bmp"); }, ExitCode::DataErr,
              "10000000x5 image is wider than the limit");
  expectError([] { seg::decodePhoto(bytesOf(test::bmpHeaderClaiming(1, -50'000'000)), "s.bmp"); }, ExitCode::DataErr,
              "1x50000000 image is taller than the limit");
  expectError([] { seg::decodeMask(bytesOf(test::tiffHeaderClaiming(10'000'000, 5)), "s.tiff"); }, ExitCode::DataErr,
              "10000000x5 image is wider than the limit");
  expectError([] { seg::decodePhoto(bytesOf(std::string("P6 50000000 1 255\n")), "s.ppm"); }, ExitCode::DataErr,
              "50000000x1 image is wider than the limit");
  std::string jpeg = test::encodeJpeg(test::asymmetricPicture(8, 8));
  const std::size_t sof = jpeg.find("\xff\xc0");
  jpeg[sof + 5] = '\x02';  // height 0x02fa = 762
  jpeg[sof + 6] = '\xfa';
  jpeg[sof + 7] = '\xff';  // width 0xffff = 65535: 49.9 megapixels
  jpeg[sof + 8] = '\xff';
  expectError([&] { seg::decodeScribble(bytesOf(jpeg), "s.jpg", 65535, 762); }, ExitCode::DataErr,
              "65535x762 image is wider than the limit");
  // The limit itself decodes.
  Mask edge(16384, 2);
  edge.set(16383, 1, true);
  EXPECT_EQ(seg::decodeMask(seg::encodePng(edge), "edge.png"), edge);
}

// ---- OS/2 bitmaps (class 12) ----

TEST(ImageIo, Os2BitmapsDecode) {
  const Image picture = test::asymmetricPicture(13, 7);
  const std::string bmp24 = test::os2Bmp(picture);
  const seg::ImageHeader h = seg::readImageHeader(bytesOf(bmp24), "os2.bmp");
  EXPECT_EQ(h.width, 13);
  EXPECT_EQ(h.height, 7);
  EXPECT_EQ(seg::decodePhoto(bytesOf(bmp24), "os2.bmp"), picture);
  EXPECT_EQ(seg::decodePhoto(bytesOf(test::os2Bmp(picture, true)), "os2p.bmp"), test::os2PaletteImage(13, 7));
  // An OS/2 scribble: red and blue pixels as labels.
  Image strokes(9, 5, 3, 0);
  strokes.at(2, 1)[0] = 255;
  strokes.at(7, 4)[2] = 255;
  const LabelMap l = seg::decodeScribble(bytesOf(test::os2Bmp(strokes)), "s.bmp", 9, 5);
  EXPECT_EQ(l.at(2, 1), Label::Foreground);
  EXPECT_EQ(l.at(7, 4), Label::Background);
  EXPECT_EQ(l.count(Label::Unmarked), 43u);
  // Its 16-bit size fields are read as such: 65535 x 65535 is over the megapixel limit, not misread.
  std::string huge = bmp24;
  huge[18] = huge[19] = huge[20] = huge[21] = '\xff';
  expectError([&] { seg::decodePhoto(bytesOf(huge), "h.bmp"); }, ExitCode::DataErr,
              "65535x65535 image is larger than the 50 megapixel limit");
}

TEST(ImageIo, BitmapHeadersOpenCvCannotReadAreRefusedAsUnsupported) {
  std::string bmp = test::bmpHeaderClaiming(4, 4);
  bmp[14] = 16;  // OS/2 2.x's short 16-byte header
  expectError([&] { seg::decodePhoto(bytesOf(bmp), "s.bmp"); }, ExitCode::DataErr,
              "unsupported BMP variant (a 16-byte DIB header");
}

// ---- file reading (class 17) ----

TEST(ImageIo, LargeFilesAreJudgedByTheirFirstBytes) {
  const fs::path dir = fs::temp_directory_path() / ("fish_image_io_prefix_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto sparse = [&](const std::string& name, const std::string& head, std::uintmax_t size) {
    test::writeBytes(dir / name, head);
    fs::resize_file(dir / name, size);
    return dir / name;
  };
  expectError([&] { seg::loadPhoto(sparse("text.png", "not an image at all", 100 << 20)); }, ExitCode::DataErr,
              "not an image in a supported format");
  expectError([&] { seg::loadPhoto(sparse("huge.png", test::pngHeaderClaiming(20000, 20000), 100 << 20)); },
              ExitCode::DataErr, "20000x20000 image is larger than the 50 megapixel limit");
  expectError([&] { seg::loadMask(sparse("strip.bmp", test::bmpHeaderClaiming(50'000'000, 1), 100 << 20)); },
              ExitCode::DataErr, "wider than the limit of 16384");
  expectError([&] { seg::loadPhoto(sparse("big.png", test::pngHeaderClaiming(10, 10), seg::kMaxImageFileBytes + 1)); },
              ExitCode::DataErr, "file is larger than the limit of 512 MiB for an image");
  fs::remove_all(dir);
}

TEST(ImageIo, SharedPhotosLoad) {
  const Image img = seg::loadPhoto(fs::path(FISH_DATA_DIR) / "coraltrout" / "photo.png");
  EXPECT_EQ(img.width, 566);
  EXPECT_EQ(img.height, 256);
  EXPECT_EQ(img.channels, 3);
}

}  // namespace
