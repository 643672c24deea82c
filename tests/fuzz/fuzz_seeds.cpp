// Writes the seed corpora of the fuzz targets: small valid inputs of each kind, made by our own writers (so they
// follow the current file formats) and by OpenCV's encoders for the photo formats.
//   fuzz_seeds OUT_DIR   ->   OUT_DIR/model/*.glb, OUT_DIR/project/*.fishproj, OUT_DIR/photo/*, OUT_DIR/scribble/*
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "geom/error.h"
#include "geom/strokes.h"
#include "io/model_file.h"
#include "io/project_file.h"
#include "io_test_model.h"
#include "io_test_project.h"
#include "seg/image_io.h"
#include "support/test_images.h"

namespace fs = std::filesystem;

namespace {

void writeFile(const fs::path& path, const void* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) throw fish::Error(fish::ExitCode::CantCreate, path.string() + ": cannot write");
}
void writeFile(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  writeFile(path, bytes.data(), bytes.size());
}
void writeFile(const fs::path& path, const std::string& text) { writeFile(path, text.data(), text.size()); }

// A small BGR(A) test picture with some structure for the codecs.
cv::Mat picture(int w, int h, int type) {
  cv::Mat m(h, w, type);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < m.channels(); ++c) {
        const int v = (x * 37 + y * 11 + c * 70) & 255;
        if (m.depth() == CV_16U)
          m.ptr<std::uint16_t>(y)[x * m.channels() + c] = static_cast<std::uint16_t>(v * 257);
        else
          m.ptr<std::uint8_t>(y)[x * m.channels() + c] = static_cast<std::uint8_t>(v);
      }
  return m;
}

void encodeTo(const fs::path& path, const std::string& ext, const cv::Mat& m, const std::vector<int>& params = {}) {
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(ext, m, bytes, params)) throw fish::Error(fish::ExitCode::Software, "cannot encode " + ext);
  writeFile(path, bytes);
}

fish::LabelMap scribble(int w, int h) {
  fish::LabelMap l(w, h);
  for (int y = 1; y < h - 1; ++y) {
    l.set(w / 2, y, fish::Label::Foreground);
    l.set(0, y, fish::Label::Background);
  }
  return l;
}

// A small segmented project (48x24 photo: body, dorsal fin, paired pectoral fin) and the model fish::buildModel
// makes of it with the smallest counts, so that the seed .glb stays a few KB.
fish::FishModel smallBuiltModel() {
  using namespace fish::io::test;
  constexpr int w = 48, h = 24;
  fish::Project p;
  p.photoPath = "small.png";
  p.photo = fish::Image(w, h, 3);
  for (std::size_t i = 0; i < p.photo.pixels.size(); ++i) p.photo.pixels[i] = static_cast<std::uint8_t>(60 + i % 151);
  auto inBody = [](double x, double y) {
    const double u = (x - 24) / 17.0, v = (y - 13) / 6.0;
    return u * u + v * v <= 1.0;
  };
  auto inPectoral = [](double x, double y) {
    const double u = (x - 32) / 4.0, v = (y - 14) / 2.0;
    return u * u + v * v <= 1.0;
  };
  setSegmented(p, fish::Part::Body,
               maskWhere(w, h, [&](double x, double y) { return inBody(x, y) && !inPectoral(x, y); }));
  setSegmented(p, fish::Part::Pectoral, maskWhere(w, h, inPectoral));
  setSegmented(p, fish::Part::Dorsal, maskWhere(w, h, [&](double x, double y) {
                 return !inBody(x, y) && inTriangle(x, y, 16, 8, 30, 8, 20, 1);
               }));
  fish::ModelParams params;
  params.sections = 4;
  params.sectionPoints = 4;
  params.sectionSamples = 8;
  params.bodySplinePoints = 8;
  params.finSplinePoints = 6;
  return fish::buildModel(p, params);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 64;
  }
  try {
    const fs::path out = argv[1];
    for (const char* t : {"model", "project", "photo", "scribble"}) fs::create_directories(out / t);

    using namespace fish::io::test;
    writeFile(out / "model" / "small_fish.glb",
              [] {
                const fish::FishModel m = smallBuiltModel();
                return fish::io::encodeModelGlb(m, fish::bodyMesh(m), fish::finMeshes(m));
              }());
    writeFile(out / "model" / "no_fins.glb", fish::io::encodeModelGlb(makeHandModel(), tetrahedron(20, 15, 5), {}));

    writeFile(out / "project" / "full.fishproj", fish::io::serializeProject(makeFullProject()));
    fish::Project photoOnly;
    photoOnly.photoPath = "p.png";
    photoOnly.photo = fish::Image(3, 2, 3);
    writeFile(out / "project" / "photo_only.fishproj", fish::io::serializeProject(photoOnly));

    const fs::path photo = out / "photo";
    encodeTo(photo / "rgb.png", ".png", picture(8, 6, CV_8UC3));
    encodeTo(photo / "rgba.png", ".png", picture(5, 4, CV_8UC4));
    encodeTo(photo / "gray16.png", ".png", picture(4, 3, CV_16UC1));
    encodeTo(photo / "palette_like.png", ".png", picture(7, 2, CV_8UC1), {cv::IMWRITE_PNG_BILEVEL, 1});
    encodeTo(photo / "baseline.jpg", ".jpg", picture(16, 8, CV_8UC3), {cv::IMWRITE_JPEG_QUALITY, 50});
    encodeTo(photo / "progressive.jpg", ".jpg", picture(9, 9, CV_8UC3),
             {cv::IMWRITE_JPEG_PROGRESSIVE, 1, cv::IMWRITE_JPEG_QUALITY, 40});
    encodeTo(photo / "gray.jpg", ".jpg", picture(8, 8, CV_8UC1), {cv::IMWRITE_JPEG_QUALITY, 30});
    encodeTo(photo / "rgb.bmp", ".bmp", picture(5, 3, CV_8UC3));
    encodeTo(photo / "rgb.tiff", ".tiff", picture(4, 4, CV_8UC3));
    encodeTo(photo / "lossy.webp", ".webp", picture(8, 8, CV_8UC3), {cv::IMWRITE_WEBP_QUALITY, 50});
    encodeTo(photo / "lossless.webp", ".webp", picture(6, 4, CV_8UC4), {cv::IMWRITE_WEBP_QUALITY, 101});
    encodeTo(photo / "rgb.ppm", ".ppm", picture(4, 3, CV_8UC3));
    encodeTo(photo / "gray.pgm", ".pgm", picture(4, 3, CV_8UC1));
    // EXIF orientations (both byte orders) and OS/2 1.x bitmaps (issue 8).
    const fish::Image small = fish::test::asymmetricPicture(10, 6);
    writeFile(photo / "exif6.jpg", fish::test::withExifOrientation(fish::test::encodeJpeg(small, 60), 6));
    writeFile(photo / "exif3_be.jpg", fish::test::withExifOrientation(fish::test::encodeJpeg(small, 60), 3, true));
    writeFile(photo / "os2.bmp", fish::test::os2Bmp(small));
    writeFile(photo / "os2_palette.bmp", fish::test::os2Bmp(small, true));

    const fs::path scr = out / "scribble";
    writeFile(scr / "labels.png", fish::seg::encodeScribble(scribble(12, 8)));
    cv::Mat rgb(6, 10, CV_8UC3, cv::Scalar(0, 0, 0));
    rgb.at<cv::Vec3b>(2, 3) = {0, 0, 255};
    rgb.at<cv::Vec3b>(4, 1) = {255, 0, 0};
    encodeTo(scr / "rgb.png", ".png", rgb);
    encodeTo(scr / "rgba16.png", ".png", picture(4, 4, CV_16UC4));
    encodeTo(scr / "gray.png", ".png", picture(3, 3, CV_8UC1));
    fish::Image strokes(7, 5, 3, 0);
    strokes.at(1, 1)[0] = 255;
    strokes.at(5, 3)[2] = 255;
    writeFile(scr / "exif8.jpg", fish::test::withExifOrientation(fish::test::encodeJpeg(strokes, 90), 8));
    writeFile(scr / "os2.bmp", fish::test::os2Bmp(strokes));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_seeds: %s\n", e.what());
    return 70;
  }
  return 0;
}
