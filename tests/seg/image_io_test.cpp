#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "geom/error.h"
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

TEST(ImageIo, SharedPhotosLoad) {
  const Image img = seg::loadPhoto(fs::path(FISH_DATA_DIR) / "coraltrout" / "photo.png");
  EXPECT_EQ(img.width, 566);
  EXPECT_EQ(img.height, 256);
  EXPECT_EQ(img.channels, 3);
}

}  // namespace
