// The media catalogue (issue 8, classes 3, 4, 9, 10, 11, 12, 17): images, models and projects whose content or size
// the program used to get wrong, and runs under process limits, each against the real fishmodel executable as a
// child process in a folder of its own. Every case expects its exit code and a substring of its one-line message
// (of stdout when it succeeds), no signal, no hang (a time limit per case), nothing on stdout on failure, every file
// that was in its folder before unchanged (SHA-256) and nothing added but the outputs it names, and a peak resident
// set within the memory goal: at most 50 x the size of its input files + 300 MB and never above 1.5 GB (tighter
// for the cases whose point is not reading a large file whole). Cases that succeed also check what they wrote
// against an oracle (the expected rotation of a known picture, a reference render, ...).
//
// ctest lists each case as BadInputMedia/Catalogue.Case/<name>. FISH_CATALOGUE_VERBOSE=1 prints every case's exit
// status, message, peak RSS and input size (the README's worst figures come from that); FISH_CATALOGUE_KEEP=1
// keeps each case's folder.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/app_test_util.h"
#include "app/catalogue_inputs.h"
#include "geom/contour.h"
#include "io/model_database.h"
#include "io/model_file.h"
#include "io/project_file.h"
#include "io/sha256.h"
#include "seg/image_io.h"
#include "support/test_images.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace fish;
using test::builtGlb;
using test::builtModel;
using test::files;
using test::Files;
using test::handGlb;
using test::projectText;
using test::projectWith;
using test::toString;

namespace {


std::string mib(std::uint64_t bytes) { return std::to_string((bytes + (1 << 20) - 1) >> 20); }
std::span<const std::uint8_t> bytesOf(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// ---- inputs ---------------------------------------------------------------------------------------------------

// A 96x64 photo, as stored: an orange ellipse on a blue background, off-centre (centre (30, 22), radii 18 x 12) so
// that every orientation puts it somewhere else.
constexpr int kW = 96, kH = 64;
bool inBlob(int x, int y) {
  const double dx = (x - 30) / 18.0, dy = (y - 22) / 12.0;
  return dx * dx + dy * dy <= 1.0;
}
Image blobPicture() {
  Image img(kW, kH, 3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      std::uint8_t* p = img.at(x, y);
      const bool in = inBlob(x, y);
      p[0] = static_cast<std::uint8_t>(in ? 230 : 40 + (x % 7));
      p[1] = static_cast<std::uint8_t>(in ? 140 + (y % 5) : 80);
      p[2] = static_cast<std::uint8_t>(in ? 40 : 160 + (y % 9));
    }
  return img;
}
const std::string& blobJpeg() {
  static const std::string s = test::encodeJpeg(blobPicture(), 95);
  return s;
}
// The blob's mask as shown for orientation o.
Mask shownBlob(int o) {
  Image m(kW, kH, 1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) m.at(x, y)[0] = inBlob(x, y) ? 255 : 0;
  const Image shown = test::displayedImage(m, o);
  Mask out(shown.width, shown.height);
  for (int y = 0; y < shown.height; ++y)
    for (int x = 0; x < shown.width; ++x) out.set(x, y, shown.at(x, y)[0] != 0);
  return out;
}
// A scribble in the displayed frame of orientation o: red on the blob's middle, blue along the border.
std::string displayedScribble(int o) {
  const Mask blob = shownBlob(o);
  LabelMap l(blob.width, blob.height);
  double cx = 0, cy = 0;
  int n = 0;
  for (int y = 0; y < blob.height; ++y)
    for (int x = 0; x < blob.width; ++x)
      if (blob.at(x, y)) {
        cx += x;
        cy += y;
        ++n;
      }
  cx /= n;
  cy /= n;
  for (int y = 0; y < blob.height; ++y)
    for (int x = 0; x < blob.width; ++x) {
      if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= 9.0) l.set(x, y, Label::Foreground);
      if (x < 2 || y < 2 || x >= blob.width - 2 || y >= blob.height - 2) l.set(x, y, Label::Background);
    }
  return toString(seg::encodeScribble(l));
}

// The built model's file with its photo size (and so every texture's photo-size) declared as w x h.
std::string glbWithPhoto(int w, int h) {
  io::test::Glb g = io::test::splitGlb(builtGlb());
  g.doc["asset"]["extras"]["fishmodel"]["photo"] = {{"width", w}, {"height", h}};
  return io::test::joinGlb(g);
}
int texturedParts(const FishModel& m) {
  int n = m.bodyTexture.empty() ? 0 : 1;
  for (const FinModel& f : m.fins) n += f.texture.empty() ? 0 : 1;
  return n;
}


std::string maskPng(int w, int h, const std::function<bool(int, int)>& inside) {
  Mask m(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.set(x, y, inside(x, y));
  return toString(seg::encodePng(m));
}
std::string goodTarget() {
  return maskPng(60, 40, [](int x, int y) { return x >= 5 && x < 55 && y >= 10 && y < 30; });
}

// ---- folder snapshots -----------------------------------------------------------------------------------------

// A folder snapshot that keeps a file's SHA-256 and size, not its bytes (some inputs here are hundreds of MB).
test::FolderSnapshot snapshot(const fs::path& dir) {
  return test::snapshotFolder(
      dir, [](const fs::path& p) { return io::sha256Hex(test::slurp(p)) + " " + std::to_string(fs::file_size(p)); });
}
std::uint64_t inputBytes(const fs::path& dir) {
  std::uint64_t n = 0;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != decltype(it)(); it.increment(ec))
    if (it->is_regular_file()) n += it->file_size();
  return n;
}

// ---- the table ------------------------------------------------------------------------------------------------


struct Case {
  std::string name;
  int code;
  std::string needle;             // in stderr; in stdout when code is 0
  std::vector<std::string> args;  // "@rel" is the case folder's path rel
  std::function<void(const fs::path&)> setup;
  std::vector<std::string> outputs = {};  // relative paths that may appear (a case that fails may write none)
  std::function<void(const fs::path&)> check = nullptr;  // more expectations on the folder afterwards
  test::ChildOptions options = {};
  double maxRssMb = 0;  // a bound tighter than the goal, where one applies
};

// A file of `size` bytes that starts with `head`, the rest a hole (no disk, and no memory to write it).
std::function<void(const fs::path&)> sparseFile(std::string rel, std::string head, std::uintmax_t size,
                                                Files more = {}) {
  return [=](const fs::path& dir) {
    files(more)(dir);
    test::writeBytes(dir / rel, head);
    fs::resize_file(dir / rel, size);
  };
}
// Files, then a database folder `db` of the built and the hand-made model with a current index (fit cases).
std::function<void(const fs::path&)> withDb(Files f) {
  return [f = std::move(f)](const fs::path& dir) {
    files({{"db/a.glb", builtGlb()}, {"db/b.glb", handGlb()}})(dir);
    files(f)(dir);
    io::ModelDatabase db(dir / "db", false);
    (void)db.list();
  };
}

const std::vector<std::string> k_segmentOutputs = {"out", "out/body_mask.png", "out/body_texture.png",
                                                   "out/contours.json"};
std::vector<std::string> segmentArgs(const std::string& photo, const std::string& scribble = "@s.png") {
  return {"segment", photo, "--part", "body=" + scribble, "-o", "@out"};
}

// After `segment`: the body mask matches `truth` (IoU; a 700-pixel blob loses or gains a pixel along its edge
// under JPEG's colour blur, and each such pixel is 0.15 %), not any of `wrong` (where a mistaken frame would put
// it), and the texture holds `photo`'s pixels wherever it is opaque, with alpha = the mask.
std::function<void(const fs::path&)> segmentedAs(Mask truth, Image photo, std::vector<Mask> wrong = {}) {
  return [=](const fs::path& dir) {
    const Mask mask = seg::loadMask(dir / "out" / "body_mask.png");
    ASSERT_EQ(mask.width, truth.width);
    ASSERT_EQ(mask.height, truth.height);
    EXPECT_GE(iou(mask, truth), 0.8);
    for (const Mask& w : wrong)
      if (w.width == mask.width && !(w == truth)) EXPECT_LT(iou(mask, w), 0.2);
    const Image tex = seg::decodePng(bytesOf(test::slurp(dir / "out" / "body_texture.png")), "texture");
    ASSERT_EQ(tex.width, photo.width);
    ASSERT_EQ(tex.channels, 4);
    int opaque = 0;
    for (int y = 0; y < tex.height; ++y)
      for (int x = 0; x < tex.width; ++x) {
        const std::uint8_t* t = tex.at(x, y);
        EXPECT_EQ(t[3] != 0, mask.at(x, y));
        if (t[3] == 0) continue;
        ++opaque;
        for (int c = 0; c < 3; ++c)
          if (t[c] != photo.at(x, y)[c]) {
            ADD_FAILURE() << "texture pixel (" << x << ", " << y << ") is not the photo's";
            return;
          }
      }
    EXPECT_GT(opaque, 100);
  };
}

// Render cases: out.png must be byte-identical to ref.png, which the setup renders without limits (and with
// llvmpipe's threaded rasterizer, LP_NUM_THREADS=4: the normal render the issue compares against).
std::function<void(const fs::path&)> renderWithReference(std::vector<std::string> extra) {
  return [extra = std::move(extra)](const fs::path& dir) {
    files({{"m.glb", builtGlb()}})(dir);
    std::vector<std::string> args = {"render", (dir / "m.glb").string(), "-o", (dir / "ref.png").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    test::ChildOptions opt;
    opt.env = {{"LP_NUM_THREADS", "4"}};
    const test::ChildResult r = test::runFishmodel(args, dir.parent_path(), opt);
    ASSERT_EQ(r.status, 0) << r.err;
    fs::permissions(dir, fs::perms::all);  // "nobody" writes out.png here
  };
}
void sameAsReference(const fs::path& dir) {
  const std::string ref = test::slurp(dir / "ref.png"), out = test::slurp(dir / "out.png");
  ASSERT_FALSE(ref.empty());
  EXPECT_TRUE(out == ref) << "the render under the limit differs from the reference (" << out.size() << " vs "
                          << ref.size() << " bytes)";
}
test::ChildOptions nobodyWithNproc(rlim_t n, std::vector<std::pair<std::string, std::string>> env = {}) {
  test::ChildOptions o;
  o.asNobody = true;
  o.seconds = 120;
  o.limits = {{RLIMIT_NPROC, n}};
  o.env = std::move(env);
  return o;
}

std::vector<Case> catalogue() {
  std::vector<Case> c;

  // ---- class 3: EXIF orientation. The rule: honour it; scribbles are in the displayed frame. ----
  for (int o = 1; o <= 8; ++o) {
    const std::string jpeg = test::withExifOrientation(blobJpeg(), o, o % 2 == 0);
    const Image shown = test::displayedImage(seg::decodePhoto(bytesOf(blobJpeg()), "plain.jpg"), o);
    std::vector<Mask> others;
    for (int k = 1; k <= 8; ++k) others.push_back(shownBlob(k));
    c.push_back({"ExifOrientation" + std::to_string(o) + "Segment", 0, "\"name\":\"body\"",
                 segmentArgs("@photo.jpg"), files({{"photo.jpg", jpeg}, {"s.png", displayedScribble(o)}}),
                 k_segmentOutputs, segmentedAs(shownBlob(o), shown, others)});
  }
  c.push_back({"ExifScribbleInTheStoredFrame", 65, "scribble is 96x64 but the photo is 64x96 as displayed",
               segmentArgs("@photo.jpg"),
               files({{"photo.jpg", test::withExifOrientation(blobJpeg(), 6)}, {"s.png", displayedScribble(1)}})});
  c.push_back({"ExifScribbleInTheStoredFrameOrientation8", 65, "as displayed (EXIF orientation applied",
               {"build", "@photo.jpg", "--part", "body=@s.png", "-o", "@m.glb"},
               files({{"photo.jpg", test::withExifOrientation(blobJpeg(), 8, true)}, {"s.png", displayedScribble(3)}})});
  c.push_back({"ExifBuildModelInTheDisplayedFrame", 0, "\"parts\":[\"body\"]",
               {"build", "@photo.jpg", "--part", "body=@s.png", "-o", "@m.glb"},
               files({{"photo.jpg", test::withExifOrientation(blobJpeg(), 6)}, {"s.png", displayedScribble(6)}}),
               {"m.glb"}, [](const fs::path& dir) {
                 const FishModel m = io::loadModel(dir / "m.glb");
                 EXPECT_EQ(m.photoWidth, kH);
                 EXPECT_EQ(m.photoHeight, kW);
                 // The model's texture is the displayed photo under the blob (away from the cut-out's edge, whose
                 // outermost texels get the colours just inside: fillTransparentColors' erodeTexels).
                 const Image shown = test::displayedImage(seg::decodePhoto(bytesOf(blobJpeg()), "plain.jpg"), 6);
                 const Mask blob = shownBlob(6);
                 auto solid = [&](int x, int y) {
                   return x >= 0 && y >= 0 && x < m.bodyTexture.width && y < m.bodyTexture.height &&
                          m.bodyTexture.at(x, y)[3] >= 128;
                 };
                 int same = 0, inside = 0;
                 for (int y = 0; y < shown.height; ++y)
                   for (int x = 0; x < shown.width; ++x)
                     if (blob.at(x, y) && solid(x, y) && solid(x - 1, y) && solid(x + 1, y) && solid(x, y - 1) &&
                         solid(x, y + 1)) {
                       ++inside;
                       same += std::equal(shown.at(x, y), shown.at(x, y) + 3, m.bodyTexture.at(x, y));
                     }
                 EXPECT_GT(inside, 400);
                 EXPECT_EQ(same, inside);
               }});
  c.push_back({"ExifEditLoadsARotatedPhoto", 69, "no display", {"edit", "@photo.jpg"},
               files({{"photo.jpg", test::withExifOrientation(blobJpeg(), 6)}})});
  c.push_back({"ExifJpegScribbleRotatedToo", 0, "\"name\":\"body\"", segmentArgs("@photo.png", "@s.jpg"),
               [](const fs::path& dir) {
                 // The photo as displayed for orientation 5 (a PNG), the scribble a JPEG stored in the photo's
                 // stored frame and tagged 5: shown, it lands on the blob.
                 const Image shown = test::displayedImage(blobPicture(), 5);
                 test::writeBytes(dir / "photo.png", toString(seg::encodePng(shown)));
                 Image strokes(kW, kH, 3, 255);  // white = unmarked
                 for (int y = 0; y < kH; ++y)
                   for (int x = 0; x < kW; ++x) {
                     std::uint8_t* p = strokes.at(x, y);
                     if ((x - 30) * (x - 30) + (y - 22) * (y - 22) <= 16) p[0] = 255, p[1] = p[2] = 0;
                     if (x < 3 || y < 3 || x >= kW - 3 || y >= kH - 3) p[0] = p[1] = 0, p[2] = 255;
                   }
                 test::writeBytes(dir / "s.jpg", test::withExifOrientation(test::encodeJpeg(strokes, 100), 5));
               },
               k_segmentOutputs, segmentedAs(shownBlob(5), test::displayedImage(blobPicture(), 5))});
  {
    // A fit target stored 60x40 and tagged 6 is a 40x60 mask: the fit works in that frame.
    Image stored(60, 40, 3, 0);
    for (int y = 8; y < 32; ++y)
      for (int x = 5; x < 55; ++x) stored.at(x, y)[0] = stored.at(x, y)[1] = stored.at(x, y)[2] = 255;
    c.push_back({"ExifFitTargetRotated", 0, "\"size\":[40,60]",
                 {"fit", "--db", "@db", "--target", "@t.jpg", "-o", "@o.glb", "--iterations", "1"},
                 withDb({{"t.jpg", test::withExifOrientation(test::encodeJpeg(stored, 100), 6)}}),
                 {"o.glb"}});
  }

  // ---- class 4: a JPEG cut off is refused, at any offset. ----
  {
    const std::string& j = blobJpeg();
    const std::size_t sos = j.find("\xff\xda");
    const std::size_t dht = j.find("\xff\xc4");
    const std::size_t scan = sos + 14;  // after the 3-component scan header
    for (int pct : {10, 50, 90}) {
      const std::size_t cut = scan + (j.size() - 2 - scan) * static_cast<std::size_t>(pct) / 100;
      c.push_back({"JpegCutInScanAt" + std::to_string(pct) + "Percent", 65,
                   "truncated JPEG (the file ends inside its image data", segmentArgs("@photo.jpg"),
                   files({{"photo.jpg", j.substr(0, cut)}, {"s.png", displayedScribble(1)}})});
    }
    c.push_back({"JpegMissingOnlyItsEndMarker", 65, "without the end-of-image marker", segmentArgs("@photo.jpg"),
                 files({{"photo.jpg", j.substr(0, j.size() - 2)}, {"s.png", displayedScribble(1)}})});
    c.push_back({"JpegCutInItsTables", 65, "truncated JPEG (the file ends before its image data)",
                 segmentArgs("@photo.jpg"),
                 files({{"photo.jpg", j.substr(0, dht + 10)}, {"s.png", displayedScribble(1)}})});
    c.push_back({"JpegCutInItsScanHeader", 65, "truncated JPEG", segmentArgs("@photo.jpg"),
                 files({{"photo.jpg", j.substr(0, sos + 6)}, {"s.png", displayedScribble(1)}})});
    c.push_back({"JpegEndMarkerWithoutScan", 65, "JPEG without image data", segmentArgs("@photo.jpg"),
                 files({{"photo.jpg", j.substr(0, sos) + "\xff\xd9"}, {"s.png", displayedScribble(1)}})});
    c.push_back({"JpegCutScribble", 65, "s.jpg: truncated JPEG", segmentArgs("@photo.jpg", "@s.jpg"),
                 files({{"photo.jpg", j}, {"s.jpg", test::encodeJpeg(blobPicture()).substr(0, 900)}})});
    c.push_back({"JpegCutInEdit", 65, "truncated JPEG", {"edit", "@photo.jpg"},
                 files({{"photo.jpg", j.substr(0, j.size() * 2 / 3)}})});
    const std::string target = test::encodeJpeg(test::asymmetricPicture(60, 40));
    c.push_back({"JpegCutFitTarget", 65, "truncated JPEG", {"fit", "--db", "@db", "--target", "@t.jpg", "-o", "@o.glb"},
                 withDb({{"t.jpg", target.substr(0, target.size() - 20)}, {"o.glb", "old"}})});
    const std::string progressive = test::encodeJpeg(blobPicture(), 90, {cv::IMWRITE_JPEG_PROGRESSIVE, 1});
    c.push_back({"JpegProgressiveCutBetweenScans", 65, "truncated JPEG (the file ends inside its image data",
                 segmentArgs("@photo.jpg"),
                 files({{"photo.jpg", progressive.substr(0, progressive.rfind("\xff\xda"))},
                        {"s.png", displayedScribble(1)}})});
    c.push_back({"JpegWithBytesAfterItsEnd", 0, "\"name\":\"body\"", segmentArgs("@photo.jpg"),
                 files({{"photo.jpg", j + std::string(64, '\0')}, {"s.png", displayedScribble(1)}}), k_segmentOutputs,
                 segmentedAs(shownBlob(1), seg::decodePhoto(bytesOf(j), "plain.jpg"))});
  }

  // ---- class 9: renders under RLIMIT_NPROC as an unprivileged user (threads cannot be made): no hang. ----
  c.push_back({"RenderWithoutThreads", 0, "\"covered_px\"", {"render", "@m.glb", "-o", "@out.png"},
               renderWithReference({}), {"out.png"}, sameAsReference, nobodyWithNproc(1)});
  c.push_back({"RenderSilhouetteWithoutThreads", 0, "\"silhouette\":true",
               {"render", "@m.glb", "-o", "@out.png", "--silhouette", "--view", "three-quarter"},
               renderWithReference({"--silhouette", "--view", "three-quarter"}), {"out.png"}, sameAsReference,
               nobodyWithNproc(1)});
  c.push_back({"RenderWithoutThreadsUserAskedForThreads", 0, "\"covered_px\"",
               {"render", "@m.glb", "-o", "@out.png", "--size", "200x120"}, renderWithReference({"--size", "200x120"}),
               {"out.png"}, sameAsReference, nobodyWithNproc(1, {{"LP_NUM_THREADS", "3"}})});
  c.push_back({"FitWithoutThreads", 0, "\"iou\"",
               {"fit", "--db", "@db", "--target", "@t.png", "-o", "@o.glb", "--iterations", "2"},
               [](const fs::path& dir) {
                 withDb({{"t.png", goodTarget()}})(dir);
                 fs::permissions(dir, fs::perms::all);
               },
               {"o.glb"}, nullptr, nobodyWithNproc(1)});
  {
    // Under a 1 GB address-space limit the render still works, and nothing else is printed (libEGL's warnings).
    test::ChildOptions mem;
    mem.limits = {{RLIMIT_AS, rlim_t{1} << 30}};
    c.push_back({"RenderUnderAMemoryLimit", 0, "\"covered_px\"", {"render", "@m.glb", "-o", "@out.png"},
                 renderWithReference({}), {"out.png"}, sameAsReference, mem});
    // Under 280 MB llvmpipe's driver cannot load: one line (69, no OpenGL), none of libEGL's own before it.
    test::ChildOptions tiny;
    tiny.limits = {{RLIMIT_AS, rlim_t{280} << 20}};
    c.push_back({"RenderUnderATinyMemoryLimit", 69, "no headless OpenGL 4.5 context", {"render", "@m.glb", "-o", "@out.png"},
                 files({{"m.glb", builtGlb()}, {"out.png", "previous picture"}}), {}, nullptr, tiny});
    c.push_back({"FitUnderATinyMemoryLimit", 69, "no headless OpenGL 4.5 context",
                 {"fit", "--db", "@db", "--target", "@t.png", "-o", "@o.glb"}, withDb({{"t.png", goodTarget()}}), {},
                 nullptr, tiny});
  }

  // ---- class 10: sides over the GL limit (16384), refused up front with 65. ----
  const Image tiny = test::asymmetricPicture(4, 4);
  c.push_back({"PhotoWiderThanTheGlLimit", 65, "16385x8 image is wider than the limit of 16384 pixels per side",
               segmentArgs("@photo.png"), files({{"photo.png", toString(seg::encodePng(Image(16385, 8, 3, 90)))},
                                                  {"s.png", displayedScribble(1)}})});
  c.push_back({"PhotoTallerThanTheGlLimit", 65, "8x16385 image is taller than the limit",
               {"build", "@photo.png", "--part", "body=@s.png", "-o", "@m.glb"},
               files({{"photo.png", toString(seg::encodePng(Image(8, 16385, 3, 90)))}, {"s.png", displayedScribble(1)}})});
  c.push_back({"PhotoAtTheGlLimitIsAccepted", 0, "\"name\":\"body\"", segmentArgs("@photo.png"),
               [](const fs::path& dir) {
                 Image photo(16384, 40, 3, 0);
                 LabelMap l(16384, 40);
                 for (int x = 0; x < 16384; ++x)
                   for (int y = 0; y < 40; ++y) {
                     const bool in = x >= 4000 && x < 12000 && y >= 8 && y < 32;
                     photo.at(x, y)[0] = in ? 220 : 20;
                     photo.at(x, y)[2] = in ? 30 : 200;
                     if (in && y == 20) l.set(x, y, Label::Foreground);
                     if (y < 2 || y >= 38 || x < 100 || x >= 16284) l.set(x, y, Label::Background);
                   }
                 test::writeBytes(dir / "photo.png", toString(seg::encodePng(photo)));
                 test::writeBytes(dir / "s.png", toString(seg::encodeScribble(l)));
               },
               k_segmentOutputs, [](const fs::path& dir) {
                 const Mask m = seg::loadMask(dir / "out" / "body_mask.png");
                 EXPECT_EQ(m.width, 16384);
                 EXPECT_TRUE(m.at(8000, 20));
                 EXPECT_FALSE(m.at(2000, 20));
                 EXPECT_FALSE(m.at(8000, 4));
               }});
  c.push_back({"ScribbleWiderThanTheGlLimit", 65, "16385x4 image is wider than the limit", segmentArgs("@photo.png"),
               files({{"photo.png", toString(seg::encodePng(tiny))},
                      {"s.png", toString(seg::encodePng(Mask(16385, 4)))}})});
  c.push_back({"ModelPhotoWiderThanTheGlLimit", 65, "asset.extras.fishmodel.photo.width",
               {"render", "@m.glb", "-o", "@out.png", "--size", "64x64"},
               files({{"m.glb", glbWithPhoto(16385, 100)}, {"out.png", "previous picture"}})});
  c.push_back({"ModelPhotoTallerThanTheGlLimit", 65, "asset.extras.fishmodel.photo.height",
               {"db", "add", "@m.glb", "--db", "@db"}, withDb({{"m.glb", glbWithPhoto(100, 20000)}})});
  c.push_back({"FitTargetWiderThanTheGlLimit", 65, "16400x3 image is wider than the limit",
               {"fit", "--db", "@db", "--target", "@t.png", "-o", "@o.glb"},
               withDb({{"t.png", maskPng(16400, 3, [](int x, int) { return x > 100 && x < 5000; })}})});
  c.push_back({"ProjectPhotoWiderThanTheGlLimit", 65, "photo.width must be",
               {"edit", "@p.fishproj"},
               files({{"p.fishproj", projectWith([](json& j) { j["photo"]["width"] = 16385; })}})});

  // ---- class 11: strips within 50 megapixels: the side limit names itself. ----
  c.push_back({"PngStrip50000000x1", 65, "50000000x1 image is wider than the limit of 16384 pixels per side",
               segmentArgs("@photo.png"), files({{"photo.png", test::pngHeaderClaiming(50'000'000, 1)},
                                                  {"s.png", displayedScribble(1)}})});
  c.push_back({"PngStrip1x50000000", 65, "1x50000000 image is taller than the limit", segmentArgs("@photo.png"),
               files({{"photo.png", test::pngHeaderClaiming(1, 50'000'000)}, {"s.png", displayedScribble(1)}})});
  c.push_back({"BmpStrip10000000x5", 65, "10000000x5 image is wider than the limit", segmentArgs("@photo.bmp"),
               files({{"photo.bmp", test::bmpHeaderClaiming(10'000'000, 5)}, {"s.png", displayedScribble(1)}})});
  c.push_back({"TiffStrip10000000x5", 65, "10000000x5 image is wider than the limit", segmentArgs("@photo.tiff"),
               files({{"photo.tiff", test::tiffHeaderClaiming(10'000'000, 5)}, {"s.png", displayedScribble(1)}})});
  c.push_back({"PnmStrip25000000x2", 65, "25000000x2 image is wider than the limit", segmentArgs("@photo.ppm"),
               files({{"photo.ppm", "P6 25000000 2 255\n"}, {"s.png", displayedScribble(1)}})});
  {
    std::string jpeg = blobJpeg();
    const std::size_t sof = jpeg.find("\xff\xc0");
    jpeg[sof + 5] = '\x02';  // height 762
    jpeg[sof + 6] = '\xfa';
    jpeg[sof + 7] = '\xff';  // width 65535
    jpeg[sof + 8] = '\xff';
    c.push_back({"JpegStrip65535x762", 65, "65535x762 image is wider than the limit", segmentArgs("@photo.jpg"),
                 files({{"photo.jpg", jpeg}, {"s.png", displayedScribble(1)}})});
  }
  c.push_back({"MaskStrip20000x2500", 65, "20000x2500 image is wider than the limit",
               {"fit", "--db", "@db", "--target", "@t.png", "-o", "@o.glb"},
               withDb({{"t.png", test::pngHeaderClaiming(20000, 2500)}})});

  // ---- class 12: OS/2 1.x bitmaps are read (OpenCV decodes them; the header reader now too). ----
  {
    const Image blob = blobPicture();
    Mask truth(kW, kH);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) truth.set(x, y, inBlob(x, y));
    c.push_back({"Os2BitmapPhoto", 0, "\"name\":\"body\"", segmentArgs("@photo.bmp"),
                 files({{"photo.bmp", test::os2Bmp(blob)}, {"s.png", displayedScribble(1)}}), k_segmentOutputs,
                 segmentedAs(truth, blob)});
    // The palette image has no blob: it only has to decode to its known pixels (checked in the texture).
    const Image palette = test::os2PaletteImage(kW, kH);
    c.push_back({"Os2BitmapScribble", 0, "\"name\":\"body\"", segmentArgs("@photo.png", "@s.bmp"),
                 [](const fs::path& dir) {
                   const Image b = blobPicture();
                   test::writeBytes(dir / "photo.png", toString(seg::encodePng(b)));
                   Image strokes(kW, kH, 3, 255);
                   for (int y = 0; y < kH; ++y)
                     for (int x = 0; x < kW; ++x) {
                       std::uint8_t* p = strokes.at(x, y);
                       if ((x - 30) * (x - 30) + (y - 22) * (y - 22) <= 9) p[0] = 255, p[1] = p[2] = 0;
                       if (x < 2 || y < 2 || x >= kW - 2 || y >= kH - 2) p[0] = p[1] = 0, p[2] = 255;
                     }
                   test::writeBytes(dir / "s.bmp", test::os2Bmp(strokes));
                 },
                 k_segmentOutputs, segmentedAs(truth, blob)});
    c.push_back({"Os2BitmapWithPalette", 69, "no display", {"edit", "@photo.bmp"},
                 files({{"photo.bmp", test::os2Bmp(palette, true)}})});
    std::string bmp = test::os2Bmp(blob);
    bmp[18] = bmp[19] = bmp[20] = bmp[21] = '\xff';
    c.push_back({"Os2BitmapClaiming65535x65535", 65, "65535x65535 image is larger than the 50 megapixel limit",
                 segmentArgs("@photo.bmp"), files({{"photo.bmp", bmp}, {"s.png", displayedScribble(1)}})});
    std::string os22 = test::bmpHeaderClaiming(8, 8);
    os22[14] = 16;
    c.push_back({"BitmapWithA16ByteHeader", 65, "unsupported BMP variant (a 16-byte DIB header",
                 segmentArgs("@photo.bmp"), files({{"photo.bmp", os22}, {"s.png", displayedScribble(1)}})});
  }

  // ---- class 17: memory. Declared sizes are checked against a budget before anything is decoded; large files
  // that are not what they should be are refused from their first bytes. ----
  {
    const int textures = texturedParts(builtModel());
    // 7000 x 7000 is within the 50 MP photo limit, but its textures (photo-size RGBA each) are not within 384 MiB.
    c.push_back({"ModelTexturesOverTheBudget", 65,
                 std::to_string(textures) + " textures of 7000x7000 take " + mib(textures * 7000ull * 7000 * 4) +
                     " MiB decoded",
                 {"render", "@m.glb", "-o", "@out.png", "--size", "64x64"},
                 files({{"m.glb", glbWithPhoto(7000, 7000)}, {"out.png", "previous picture"}})});
    c.push_back({"ModelTexturesOverTheBudgetInTheDatabase", 65, "more than the limit of 384 MiB per model",
                 {"db", "add", "@m.glb", "--db", "@db"}, withDb({{"m.glb", glbWithPhoto(7071, 7071)}})});
    c.push_back({"ModelTexturesOverTheBudgetInAFit", 65, "database model 'c'",
                 {"fit", "--db", "@db", "--target", "@t.png", "-o", "@o.glb"},
                 withDb({{"t.png", goodTarget()}, {"db/c.glb", glbWithPhoto(7000, 7000)}})});
    c.push_back({"ModelNotAGlbLargeFile", 65, "not a glTF binary (.glb) file",
                 {"render", "@m.glb", "-o", "@out.png"}, sparseFile("m.glb", "JUNKJUNKJUNK", 200 << 20), {}, nullptr,
                 {}, 80});
    c.push_back({"ModelLengthMismatchLargeFile", 65, "the GLB header says 4096 bytes, but the file has",
                 {"render", "@m.glb", "-o", "@out.png"},
                 sparseFile("m.glb", std::string("glTF\x02\0\0\0\0\x10\0\0", 12), 200 << 20), {}, nullptr, {}, 80});
    c.push_back({"ModelOverTheFileSizeLimit", 65, "file is larger than the limit of 268435456 bytes",
                 {"render", "@m.glb", "-o", "@out.png"}, sparseFile("m.glb", builtGlb(), 300 << 20), {}, nullptr, {},
                 80});
  }
  c.push_back({"ProjectImagesOverTheBudget", 65, "more than the limit of 1024 MiB per project", {"edit", "@p.fishproj"},
               files({{"p.fishproj", projectWith([](json& j) {
                         j["photo"]["width"] = 7000;
                         j["photo"]["height"] = 7000;
                       })}})});
  // 7000 x 7000 with four parts: photo 3 bytes per pixel, each part's base labels, mask and texture 6.
  c.push_back({"ProjectFourPartsOverTheBudget", 65, "its images take " + mib(7000ull * 7000 * 27) + " MiB decoded",
               {"edit", "@p.fishproj"}, files({{"p.fishproj", projectWith([](json& j) {
                                                 j["photo"]["width"] = 7000;
                                                 j["photo"]["height"] = 7000;
                                                 for (const char* p : {"adipose", "pelvic", "pectoral"})
                                                   j["parts"].erase(p);
                                               })}})});
  c.push_back({"ProjectNotJsonLargeFile", 65, "not valid JSON", {"edit", "@p.fishproj"},
               sparseFile("p.fishproj", "x this is not a project", 200 << 20), {}, nullptr, {}, 80});
  c.push_back({"ProjectSyntaxErrorEarlyInALargeFile", 65, "not valid JSON at format", {"edit", "@p.fishproj"},
               sparseFile("p.fishproj", "{\"format\": fishmodel-project", 200 << 20), {}, nullptr, {}, 80});
  c.push_back({"ProjectTopLevelArrayLargeFile", 65, "is not a project file (the top level is not a JSON object)",
               {"edit", "@p.fishproj"}, sparseFile("p.fishproj", "[0, 0, 0, 0, 0, 0, 0, 0]", 200 << 20), {}, nullptr,
               {}, 80});
  c.push_back({"ProjectOverTheFileSizeLimit", 65, "file is larger than the limit of 268435456 bytes",
               {"edit", "@p.fishproj"}, sparseFile("p.fishproj", projectText(), 1 << 30), {}, nullptr, {}, 80});
  c.push_back({"PhotoNotAnImageLargeFile", 65, "not an image in a supported format", segmentArgs("@photo.png"),
               sparseFile("photo.png", "GIF89a not supported", 200 << 20, {{"s.png", displayedScribble(1)}}), {},
               nullptr, {}, 80});
  c.push_back({"PhotoHugeHeaderLargeFile", 65, "20000x20000 image is larger than the 50 megapixel limit",
               segmentArgs("@photo.png"),
               sparseFile("photo.png", test::pngHeaderClaiming(20000, 20000), 200 << 20,
                          {{"s.png", displayedScribble(1)}}),
               {}, nullptr, {}, 80});
  c.push_back({"PhotoOverTheFileSizeLimit", 65, "file is larger than the limit of 512 MiB for an image",
               segmentArgs("@photo.png"),
               sparseFile("photo.png", toString(seg::encodePng(tiny)), 600 << 20, {{"s.png", displayedScribble(1)}}),
               {}, nullptr, {}, 80});
  c.push_back({"ScribbleNotAnImageLargeFile", 65, "s.png: not an image", segmentArgs("@photo.png"),
               sparseFile("s.png", "{\"strokes\": []}", 200 << 20, {{"photo.png", toString(seg::encodePng(blobPicture()))}}),
               {}, nullptr, {}, 80});
  c.push_back({"BuildTexturesOverTheBudget", 65, "7 textures of 5000x4000 take " + mib(7ull * 5000 * 4000 * 4) + " MiB",
               {"build", "@photo.png", "--part", "body=@s.png", "--part", "dorsal=@s.png", "--part", "caudal=@s.png",
                "--part", "anal=@s.png", "--part", "pelvic=@s.png", "--part", "pectoral=@s.png", "--part",
                "adipose=@s.png", "-o", "@m.glb"},
               [](const fs::path& dir) {
                 // A plain 5000 x 4000 photo (a small PNG) and a scribble of its size: refused before GrabCut.
                 test::writeBytes(dir / "photo.png", toString(seg::encodePng(Image(5000, 4000, 3, 60))));
                 LabelMap l(5000, 4000);
                 l.set(2500, 2000, Label::Foreground);
                 test::writeBytes(dir / "s.png", toString(seg::encodeScribble(l)));
               }});
  return c;
}

const std::vector<Case>& cases() {
  static const std::vector<Case> c = catalogue();
  return c;
}

// ---- the test -------------------------------------------------------------------------------------------------

class Catalogue : public ::testing::TestWithParam<std::size_t> {};

TEST_P(Catalogue, Case) {
  const Case& c = cases()[GetParam()];
  if (test::asanCannotHonour(c.options.limits)) GTEST_SKIP() << "address-space or process limits under ASan";
  // Named by number: a needle must not match the folder's name in a message.
  const fs::path scratch = test::freshScratch("bad_media_" + std::to_string(GetParam()));
  const fs::path dir = scratch / "case";
  fs::create_directories(dir);
  ASSERT_NO_FATAL_FAILURE(c.setup(dir));
  const auto before = snapshot(dir);
  const std::uint64_t input = inputBytes(dir);

  test::ChildOptions opt = c.options;
  if (opt.seconds == test::ChildOptions{}.seconds) opt.seconds = 120;
  const test::ChildResult r = test::runFishmodel(test::caseArgs(c.args, dir), scratch, opt);
  const double rssMb = static_cast<double>(r.maxRssKb) / 1024.0;
  if (std::getenv("FISH_CATALOGUE_VERBOSE"))
    std::fprintf(stderr, "%s: exit %d, peak RSS %.1f MiB, input %llu bytes, %.2f s: %s", c.name.c_str(), r.status,
                 rssMb, static_cast<unsigned long long>(input), r.wallSeconds,
                 (r.err.empty() ? r.out.substr(0, 200) + "\n" : r.err).c_str());
  RecordProperty("peak_rss_kib", std::to_string(r.maxRssKb));
  RecordProperty("input_bytes", std::to_string(input));

  test::expectOutcome(r, c.code, c.needle);
  test::expectPeakRssWithinBudget(r, input);  // issue 8's goal (not under ASan, test::kUnderAsan)
  if (c.maxRssMb > 0 && !test::kUnderAsan) EXPECT_LE(rssMb, c.maxRssMb) << "peak RSS: the input was read whole?";

  test::expectSameFolder(before, snapshot(dir), c.outputs);
  if (c.check && r.status == c.code) c.check(dir);
  std::error_code ec;
  if (!std::getenv("FISH_CATALOGUE_KEEP")) fs::remove_all(scratch, ec);
}

INSTANTIATE_TEST_SUITE_P(BadInputMedia, Catalogue, ::testing::Range<std::size_t>(0, cases().size()),
                         [](const ::testing::TestParamInfo<std::size_t>& info) { return cases()[info.param].name; });

TEST(MediaCatalogueSize, SeveralCasesPerClassWithUniqueNames) {
  EXPECT_GE(cases().size(), 60u);
  std::set<std::string> names;
  for (const Case& c : cases()) EXPECT_TRUE(names.insert(c.name).second) << c.name;
}

}  // namespace
