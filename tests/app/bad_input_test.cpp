// The bad-input catalogue (issue 5, section 1): one table of cases, each run against the real fishmodel executable
// as a child process in a folder of its own. Every case expects its exit code and a substring of its message
// (of stdout for the few inputs that are handled, exit 0: a stale or garbage database index is rebuilt, not
// trusted), that the child was not killed by a signal (exit < 128), and that every file that was in its folder
// before is byte-identical afterwards and nothing was added (except the paths a case names, e.g. a rebuilt index).
//
// ctest lists each case as BadInput/Catalogue.Case/<name>.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/app_test_util.h"
#include "app/catalogue_inputs.h"
#include "io/io_test_model.h"
#include "io/io_test_project.h"
#include "io/model_database.h"
#include "io/model_file.h"
#include "io/project_file.h"
#include "io/sha256.h"
#include "seg/image_io.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace fish;

namespace {

// ---- inputs the cases break -----------------------------------------------------------------------------------

const std::string& samplePhoto() {
  static const std::string s = test::slurp(fs::path(FISH_SOURCE_DIR) / "data" / "sample" / "photo.png");
  return s;
}
const std::string& sampleScribble() {
  static const std::string s = test::slurp(fs::path(FISH_SOURCE_DIR) / "data" / "sample" / "scribble_body.png");
  return s;
}
constexpr int kSampleW = 566, kSampleH = 256;

// A 48x32 baseline JPEG (ImageMagick, gradient), for the JPEG cases.
std::string tinyJpeg() {
  static const char* const hex =
      "ffd8ffe000104a46494600010100000100010000ffdb00430006040506050406060506070706080a100a0a09090a140e0f0c"
      "1017141818171416161a1d251f1a1b231c1616202c20232627292a29191f2d302d283025282928ffdb0043010707070a080a"
      "130a0a13281a161a282828282828282828282828282828282828282828282828282828282828282828282828282828282828"
      "2828282828282828ffc00011080020003003012200021101031101ffc4001600010101000000000000000000000000000005"
      "07ffc400161001010100000000000000000000000000001361ffc400160101010100000000000000000000000000000702ff"
      "c400161100030000000000000000000000000000001561ffda000c03010002110311003f00ccea553ec599470b4b9a50a954"
      "fb1611c0e6942a553ec5847039a4eb696d4fb696d5951c24ee6942da5b53eda5b447039a50b696d4fb696d11c0e69fffd9";
  std::string out;
  for (const char* p = hex; p[0] && p[1]; p += 2) out += static_cast<char>(std::stoi(std::string(p, 2), nullptr, 16));
  return out;
}

// The built and the hand-made model, the full project and the case helpers: app/catalogue_inputs.h (shared with
// bad_input_media_test.cpp).
using test::builtGlb;
using test::builtModel;
using test::Files;
using test::files;
using test::handGlb;
using test::projectText;
using test::projectWith;
using test::toString;

// The built model's file with one change to its JSON chunk.
std::string glbWith(const std::function<void(json&)>& edit) {
  io::test::Glb g = io::test::splitGlb(builtGlb());
  edit(g.doc);
  return io::test::joinGlb(g);
}
// The built model's file with one float of an attribute of meshes[2] (element 3, component 1) replaced.
std::string glbWithFloat(const char* attribute, float value) {
  io::test::Glb g = io::test::splitGlb(builtGlb());
  const int acc = g.doc["meshes"][2]["primitives"][0]["attributes"][attribute];
  std::memcpy(g.bin.data() + io::test::accessorByte(g, acc, 3, 12) + 4, &value, 4);
  return io::test::joinGlb(g);
}
// One morph target on meshes[0].primitives[0] (its own POSITION as the displacement), then `more`.
std::string glbWithMorph(const std::function<void(json&)>& more) {
  return glbWith([&](json& d) {
    json& p = d["meshes"][0]["primitives"][0];
    p["targets"] = json::array({{{"POSITION", p["attributes"]["POSITION"]}}});
    more(d);
  });
}
std::string withU32(std::string s, std::size_t at, std::uint32_t v) {
  io::test::putU32(s, at, v);
  return s;
}
std::string binChunkAt(const std::string& glb) { return std::to_string(20 + io::test::u32At(glb, 12)); }

std::string maskPng(int w, int h, bool inside) {
  Mask m(w, h);
  if (inside) m.data.assign(m.data.size(), 255);
  return toString(seg::encodePng(m));
}
std::string scribblePng(int w, int h, bool red, bool blue) {
  LabelMap l(w, h);
  for (int x = 10; x < w - 10; ++x) {
    if (red) l.set(x, h / 2, Label::Foreground);
    if (blue) l.set(x, 1, Label::Background);
  }
  return toString(seg::encodeScribble(l));
}
// A PNG that is only a signature and an IHDR claiming w x h.
std::string pngHeader(std::uint32_t w, std::uint32_t h) {
  std::string s = std::string("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (std::uint32_t v : {w, h})
    for (int k = 3; k >= 0; --k) s += static_cast<char>((v >> (8 * k)) & 0xff);
  return s + std::string("\x08\x02\0\0\0\0\0\0\0", 9);
}

// ---- the table ------------------------------------------------------------------------------------------------

struct Case {
  std::string name;
  int code;
  std::string needle;             // in stderr; in stdout when code is 0
  std::vector<std::string> args;  // "@rel" is the case folder's path rel
  std::function<void(const fs::path&)> setup;
  std::vector<std::string> mayChange = {};  // relative paths allowed to change, appear or vanish
  bool asNobody = false;                     // run the child as "nobody" when the test runs as root
  std::function<void(const fs::path&)> check = nullptr;  // more expectations on the folder afterwards
  std::vector<std::pair<int, rlim_t>> limits = {};        // setrlimit in the child (RLIMIT_FSIZE, ...)
  std::vector<std::pair<std::string, std::string>> env = {};  // in the child; "@rel" in a value is the case folder's
  std::string stdoutPath = {};                            // the child's stdout (e.g. /dev/full); default: captured
};

// Files, then a database folder `db` holding models (name, .glb bytes) with a current index.
std::function<void(const fs::path&)> withDb(Files f, Files models) {
  return [f = std::move(f), models = std::move(models)](const fs::path& dir) {
    files(f)(dir);
    fs::create_directories(dir / "db");
    for (const auto& [name, bytes] : models) test::writeBytes(dir / "db" / (name + ".glb"), bytes);
    io::ModelDatabase db(dir / "db", false);
    (void)db.list();
  };
}
// A database of a and b, then `tamper` on its folder.
std::function<void(const fs::path&)> dbThen(std::function<void(const fs::path&)> tamper) {
  return [tamper = std::move(tamper)](const fs::path& dir) {
    withDb({}, {{"a", builtGlb()}, {"b", handGlb()}})(dir);
    tamper(dir / "db");
  };
}
// After a rebuild: index.json parses and lists exactly `names`, and the list printed them.
std::function<void(const fs::path&)> indexLists(std::vector<std::string> names) {
  return [names = std::move(names)](const fs::path& dir) {
    const json j = json::parse(test::slurp(dir / "db" / "index.json"), nullptr, false);
    ASSERT_TRUE(j.is_object()) << test::slurp(dir / "db" / "index.json");
    EXPECT_EQ(j["version"], 1);
    std::vector<std::string> got;
    for (const json& m : j["models"]) got.push_back(m["name"]);
    EXPECT_EQ(got, names);
  };
}

const Files k_photoAndScribble = {{"photo.png", samplePhoto()}, {"s.png", sampleScribble()}};
std::vector<std::string> segmentArgs(const std::string& photo, const std::string& scribble = "@s.png") {
  return {"segment", photo, "--part", "body=" + scribble, "-o", "@out"};
}
// Photo cases: `photo` (bytes at photo.x) with the sample scribble.
Case photoCase(std::string name, int code, std::string needle, const std::string& file, std::string bytes) {
  return {std::move(name), code, std::move(needle), segmentArgs("@" + file),
          files({{file, std::move(bytes)}, {"s.png", sampleScribble()}})};
}
Case scribbleCase(std::string name, int code, std::string needle, std::string bytes) {
  return {std::move(name), code, std::move(needle), segmentArgs("@photo.png"),
          files({{"photo.png", samplePhoto()}, {"s.png", std::move(bytes)}})};
}
// Project cases: `edit P.fishproj` without a display loads the project and reports what is wrong with it.
Case projectCase(std::string name, int code, std::string needle, std::string bytes) {
  return {std::move(name), code, std::move(needle), {"edit", "@p.fishproj"}, files({{"p.fishproj", std::move(bytes)}})};
}
// Model cases: `render M.glb -o out.png` with an existing out.png that must stay as it is.
Case modelCase(std::string name, std::string needle, std::string bytes) {
  return {std::move(name), 65, std::move(needle), {"render", "@m.glb", "-o", "@out.png"},
          files({{"m.glb", std::move(bytes)}, {"out.png", "previous picture"}})};
}
Case uriCase(std::string name, const std::string& uri) {
  Case c = modelCase(std::move(name), "buffers[0].uri is " + json(uri).dump() + ": external URIs are not allowed",
                     glbWith([&](json& d) { d["buffers"][0]["uri"] = uri; }));
  c.args[1] = "@sub/m.glb";
  c.setup = files({{"sub/m.glb", glbWith([&](json& d) { d["buffers"][0]["uri"] = uri; })},
                   {"fish.bin", std::string(4096, 'x')},
                   {"sub/inner/x", "a folder the URI may name"},
                   {"out.png", "previous picture"}});
  return c;
}
// Fit cases: a database of a and b, a good target, an existing out.glb; `extra` arguments added.
Case fitCase(std::string name, int code, std::string needle, std::vector<std::string> extra,
             std::string target = maskPng(60, 40, false)) {
  std::vector<std::string> args = {"fit", "--db", "@db", "--target", "@target.png", "-o", "@out.glb"};
  args.insert(args.end(), extra.begin(), extra.end());
  return {std::move(name), code, std::move(needle), std::move(args),
          withDb({{"target.png", std::move(target)}, {"out.glb", "previous model"}}, {{"a", builtGlb()}, {"b", handGlb()}})};
}
std::string goodTarget() {
  Mask m(60, 40);
  for (int y = 10; y < 30; ++y)
    for (int x = 5; x < 55; ++x) m.set(x, y, true);
  return toString(seg::encodePng(m));
}

std::vector<Case> catalogue() {
  std::vector<Case> c;
  const std::string cut = samplePhoto().substr(0, samplePhoto().size() / 3);

  // Photos.
  c.push_back(photoCase("PhotoMissing", 66, "no such file", "other.png", "x"));
  c.back().args[1] = "@missing.png";
  c.push_back(photoCase("PhotoUnreadable", 66, "cannot open for reading", "photo.png", samplePhoto()));
  c.back().asNobody = true;
  {
    auto write = c.back().setup;
    c.back().setup = [write](const fs::path& dir) {
      write(dir);
      fs::permissions(dir / "photo.png", fs::perms::none);
      fs::permissions(dir, fs::perms::all);  // "nobody" may create the output folder: the photo is what fails
    };
  }
  c.push_back(photoCase("PhotoZeroBytes", 65, "empty file", "photo.png", ""));
  c.push_back(photoCase("PhotoText", 65, "not an image", "photo.png", "this is not an image at all"));
  c.push_back(photoCase("PhotoTruncatedPng", 65, "cannot decode png image (truncated file)", "photo.png", cut));
  c.push_back(photoCase("PhotoTruncatedJpeg", 65, "truncated JPEG (the file ends before its image data)", "photo.jpg",
                        tinyJpeg().substr(0, 200)));
  c.push_back(photoCase("PhotoJpegHeaderOnly", 65, "JPEG without a frame header", "photo.jpg",
                        tinyJpeg().substr(0, 30)));
  c.push_back(photoCase("PhotoHugePngHeader", 65, "20000x20000 image is larger than the 50 megapixel limit",
                        "photo.png", pngHeader(20000, 20000)));
  {
    std::string huge = tinyJpeg();
    const std::size_t sof = huge.find("\xff\xc0");
    huge[sof + 5] = '\x7f';  // height 0x7f20
    huge[sof + 7] = '\x7f';  // width 0x7f30
    c.push_back(photoCase("PhotoHugeJpegHeader", 65, "32560x32544 image is larger than the 50 megapixel limit",
                          "photo.jpg", huge));
  }
  {
    // Decoder failures inside libpng / OpenCV: they print their own lines unless silenced (one line only).
    std::string data = samplePhoto();
    for (std::size_t i = data.size() / 2; i < data.size() / 2 + 64; ++i) data[i] = static_cast<char>(data[i] ^ 0x5a);
    c.push_back(photoCase("PhotoCorruptPngData", 65, "cannot decode png image (truncated or corrupt)", "photo.png", data));
    std::string crc = samplePhoto();
    crc[29] = static_cast<char>(crc[29] ^ 1);  // the IHDR chunk's CRC
    c.push_back(photoCase("PhotoPngBadCrc", 65, "cannot decode png image (truncated or corrupt)", "photo.png", crc));
    std::string bmp = "BM";
    for (std::uint32_t v : {1000u, 0u, 54u, 40u, 100u, 100u}) bmp += std::string(reinterpret_cast<const char*>(&v), 4);
    bmp += std::string("\x01\0\x18\0", 4) + std::string(24, '\0') + std::string(100, '\x40');
    c.push_back(photoCase("PhotoTruncatedBmp", 65, "cannot decode bmp image (truncated or corrupt)", "photo.bmp", bmp));
    c.push_back(photoCase("PhotoTruncatedPnm", 65, "cannot decode pnm image (truncated or corrupt)", "photo.ppm",
                          std::string("P6 10 10 255\n") + std::string(5, '\0')));
  }
  c.push_back(photoCase("PhotoZeroSizeHeader", 65, "image has no pixels", "photo.png", pngHeader(0, 10)));
  c.push_back({"PhotoIsAFolder", 66, "not a regular file", segmentArgs("@photo.png"),
               [](const fs::path& dir) {
                 fs::create_directories(dir / "photo.png" / "inside");
                 test::writeBytes(dir / "s.png", sampleScribble());
               }});
  c.push_back({"PhotoIsAFifo", 66, "not a regular file", segmentArgs("@photo.png"), [](const fs::path& dir) {
                 ASSERT_EQ(::mkfifo((dir / "photo.png").c_str(), 0644), 0);
                 test::writeBytes(dir / "s.png", sampleScribble());
               }});

  // Scribbles.
  c.push_back(scribbleCase("ScribbleWrongSize", 65, "scribble is 100x50 but the photo is 566x256",
                           scribblePng(100, 50, true, true)));
  c.push_back(scribbleCase("ScribbleNoRedPixels", 65, "has no foreground (red) pixels",
                           scribblePng(kSampleW, kSampleH, false, true)));
  c.push_back(scribbleCase("ScribbleEmptyStrokes", 65, "has no foreground (red) pixels",
                           scribblePng(kSampleW, kSampleH, false, false)));
  c.push_back(scribbleCase("ScribbleGreyImage", 65, "has no foreground (red) pixels",
                           maskPng(kSampleW, kSampleH, true)));
  c.push_back(scribbleCase("ScribbleNoBackground", 65, "no background", scribblePng(kSampleW, kSampleH, true, false)));
  c.push_back(scribbleCase("ScribbleNotAnImage", 65, "not an image", "{\"strokes\": []}"));
  c.push_back(scribbleCase("ScribbleZeroBytes", 65, "empty file", ""));
  c.push_back(scribbleCase("ScribbleTruncated", 65, "cannot decode png image (truncated file)",
                           sampleScribble().substr(0, sampleScribble().size() / 2)));
  c.push_back(scribbleCase("ScribbleJpegOfAnotherSize", 65, "scribble is 48x32 but the photo is 566x256", tinyJpeg()));
  c.push_back({"ScribbleMissing", 66, "no such file", segmentArgs("@photo.png", "@nope.png"),
               files({{"photo.png", samplePhoto()}})});

  // Project files.
  c.push_back(projectCase("ProjectNotJson", 65, "not valid JSON", "this is { not json"));
  c.push_back(projectCase("ProjectZeroBytes", 65, "not valid JSON", ""));
  c.push_back(projectCase("ProjectTruncated", 65, "not valid JSON", projectText().substr(0, projectText().size() / 2)));
  c.push_back(projectCase("ProjectWrongVersion", 65, "has unsupported version 2",
                          projectWith([](json& j) { j["version"] = 2; })));
  c.push_back(projectCase("ProjectWrongFormat", 65, "is not a fishmodel project",
                          projectWith([](json& j) { j["format"] = "blender-scene"; })));
  c.push_back(projectCase("ProjectBadBase64", 65, "is not valid base64",
                          projectWith([](json& j) { j["photo"]["png"] = "!!not*base64!!"; })));
  c.push_back(projectCase("ProjectHashMismatch", 65, "photo data corrupted (SHA-256 does not match photo.sha256)",
                          projectWith([](json& j) { j["photo"]["sha256"] = std::string(64, '0'); })));
  c.push_back(projectCase("ProjectUnknownPart", 65, "has unknown part",
                          projectWith([](json& j) { j["parts"]["tail"] = json::object(); })));
  c.push_back(projectCase("ProjectSizeMismatch", 65, "expected",
                          projectWith([](json& j) { j["photo"]["width"] = 25; })));
  c.push_back(projectCase("ProjectValidNeedsADisplay", 69, "no display", projectText()));
  c.push_back({"ProjectIsAFolder", 66, "is a folder, not a file", {"edit", "@p.fishproj"},
               [](const fs::path& dir) { fs::create_directories(dir / "p.fishproj"); }});

  // Model files.
  const std::string& glb = builtGlb();
  c.push_back(modelCase("ModelZeroBytes", "the file is empty", ""));
  c.push_back(modelCase("ModelTruncated", "truncated: the GLB header says", glb.substr(0, glb.size() / 2)));
  c.push_back(modelCase("ModelTruncatedHeader", "shorter than the 12-byte GLB header", glb.substr(0, 7)));
  c.push_back(modelCase("ModelBadMagic", "not a glTF binary (.glb) file", "glTX" + glb.substr(4)));
  c.push_back(modelCase("ModelBadVersion", "GLB version 1 is not supported", withU32(glb, 4, 1)));
  c.push_back(modelCase("ModelLengthPastTheEnd", "truncated: the GLB header says",
                        withU32(glb, 8, static_cast<std::uint32_t>(glb.size() + 4))));
  c.push_back(modelCase("ModelJsonChunkPastTheEnd", "JSON chunk length " + std::to_string(glb.size()) +
                                                        " runs past the end of the file",
                        withU32(glb, 12, static_cast<std::uint32_t>(glb.size()))));
  {
    const std::size_t binAt = std::stoul(binChunkAt(glb));
    c.push_back(modelCase("ModelBinChunkPastTheEnd", "runs past the end of the file",
                          withU32(glb, binAt, io::test::u32At(glb, binAt) + 8)));
    c.push_back(modelCase("ModelBinChunkHuge", "BIN chunk length 4294967280 runs past the end of the file",
                          withU32(glb, binAt, 0xfffffff0u)));
  }
  c.push_back(modelCase("ModelJsonNotJson", "the JSON chunk is not valid JSON",
                        io::test::joinGlbText("{\"asset\": ", io::test::splitGlb(glb).bin)));
  c.push_back(modelCase("ModelDanglingAccessor", "refers to accessors[999]", glbWith([](json& d) {
                          d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 999;
                        })));
  c.push_back(modelCase("ModelDanglingBufferView", "accessors[2].bufferView refers to bufferViews[999]",
                        glbWith([](json& d) { d["accessors"][2]["bufferView"] = 999; })));
  c.push_back(modelCase("ModelDanglingBuffer", "bufferViews[0].buffer refers to buffers[3], the file has 1",
                        glbWith([](json& d) { d["bufferViews"][0]["buffer"] = 3; })));
  c.push_back(modelCase("ModelDanglingImage", "images[0].bufferView refers to bufferViews[999]",
                        glbWith([](json& d) { d["images"][0]["bufferView"] = 999; })));
  c.push_back(modelCase("ModelBufferViewPastItsBuffer", "bufferViews[0] bytes 0..1073741824 run past the end of buffers[0]",
                        glbWith([](json& d) { d["bufferViews"][0]["byteLength"] = 1u << 30; })));
  c.push_back(modelCase("ModelAccessorPastItsView", "runs past the end of bufferViews[", glbWith([](json& d) {
                          d["accessors"][0]["count"] = d["accessors"][0]["count"].get<int>() + 1;
                        })));
  c.push_back(uriCase("ModelUriDotDot", "../fish.bin"));
  c.push_back(uriCase("ModelUriDeepDotDot", "../../../../etc/passwd"));
  c.push_back(uriCase("ModelUriDirectory", "inner"));
  c.push_back(uriCase("ModelUriDot", "."));
  c.push_back(uriCase("ModelUriExternalFile", "fish.bin"));
  c.push_back(uriCase("ModelUriAbsolute", "/etc/passwd"));
  c.push_back(uriCase("ModelUriHttp", "https://example.com/fish.bin"));
  c.push_back(modelCase("ModelImageUriExternal", "images[0].uri is \"fish.png\": external URIs are not allowed",
                        glbWith([](json& d) {
                          d["images"][0].erase("bufferView");
                          d["images"][0]["uri"] = "fish.png";
                        })));
  c.push_back(modelCase("ModelMorphWeightsCount", "meshes[0].weights has 2 values for 1 morph targets",
                        glbWithMorph([](json& d) { d["meshes"][0]["weights"] = {0.5, 0.5}; })));
  c.push_back(modelCase("ModelNodeMorphWeightsCount", "nodes[0].weights has 3 values for 1 morph targets",
                        glbWithMorph([](json& d) { d["nodes"][0]["weights"] = {0.5, 0.5, 0.5}; })));
  c.push_back(modelCase("ModelTargetNamesLength", "meshes[0].extras.targetNames must be an array of 1 names",
                        glbWithMorph([](json& d) { d["meshes"][0]["extras"] = {{"targetNames", {"a", "b"}}}; })));
  c.push_back(modelCase("ModelDanglingMorphTarget", "targets[0].POSITION refers to accessors[77]",
                        glbWithMorph([](json& d) { d["meshes"][0]["primitives"][0]["targets"][0]["POSITION"] = 77; })));
  c.push_back(modelCase("ModelNaNPosition", "(POSITION of meshes[2].primitives[0]) has NaN at element 3",
                        glbWithFloat("POSITION", std::numeric_limits<float>::quiet_NaN())));
  c.push_back(modelCase("ModelInfPosition", "(POSITION of meshes[2].primitives[0]) has an infinite value at element 3",
                        glbWithFloat("POSITION", std::numeric_limits<float>::infinity())));
  c.push_back(modelCase("ModelNegInfNormal", "(NORMAL of meshes[2].primitives[0]) has an infinite value at element 3",
                        glbWithFloat("NORMAL", -std::numeric_limits<float>::infinity())));
  c.push_back(modelCase("ModelExtrasVersion", "model file version 7 is not supported", glbWith([](json& d) {
                          d["asset"]["extras"]["fishmodel"]["version"] = 7;
                        })));
  c.push_back(modelCase("ModelNotOurs", "not a fishmodel file: asset.extras.fishmodel is missing", glbWith([](json& d) {
                          d["asset"].erase("extras");
                          d["scenes"][0].erase("extras");
                        })));
  // Another program's re-export (its generator not ours, the parameters only in the scene's extras) whose body
  // mesh was moved: refused, naming the part.
  c.push_back(modelCase("ModelMeshEditedElsewhere", "the body mesh was edited in another program",
                        glbWith([](json& d) {
                          d["asset"].erase("extras");
                          d["asset"]["generator"] = "another exporter";
                          for (json& n : d["nodes"])
                            if (n.value("name", "") == "body") n["scale"] = {1.0, 1.1, 1.0};
                        })));
  c.push_back({"ModelIsAFolder", 66, "is a folder, not a file", {"render", "@m.glb", "-o", "@out.png"},
               [](const fs::path& dir) { fs::create_directories(dir / "m.glb"); }});
  c.push_back({"ModelMissing", 66, "no such file", {"render", "@m.glb", "-o", "@out.png"}, files({})});

  // The database and its index.
  c.push_back({"IndexGarbage", 0, "\"name\":\"b\"", {"db", "list", "--db", "@db"},
               dbThen([](const fs::path& db) { test::writeBytes(db / "index.json", "{{{ not an index"); }),
               {"db/index.json"}, false, indexLists({"a", "b"})});
  c.push_back({"IndexNamesMissingFiles", 0, "\"models\":[{", {"db", "list", "--db", "@db"},
               dbThen([](const fs::path& db) { fs::remove(db / "b.glb"); }), {"db/index.json", "db/b.glb"}, false,
               [](const fs::path& dir) {
                 indexLists({"a"})(dir);
                 EXPECT_FALSE(fs::exists(dir / "db" / "b.glb"));
               }});
  c.push_back({"IndexNamesAGhost", 0, "\"name\":\"a\"", {"db", "list", "--db", "@db"},
               dbThen([](const fs::path& db) {
                 json j = json::parse(test::slurp(db / "index.json"));
                 json ghost = j["models"][0];
                 ghost["name"] = "ghost";
                 ghost["file"] = "ghost.glb";
                 j["models"].push_back(ghost);
                 test::writeBytes(db / "index.json", j.dump());
               }),
               {"db/index.json"}, false, indexLists({"a", "b"})});
  c.push_back({"IndexPathOutsideTheFolder", 0, "\"name\":\"b\"", {"db", "list", "--db", "@db"},
               dbThen([](const fs::path& db) {
                 json j = json::parse(test::slurp(db / "index.json"));
                 j["models"][0]["name"] = "../a";
                 j["models"][0]["file"] = "../a.glb";
                 test::writeBytes(db / "index.json", j.dump());
               }),
               {"db/index.json"}, false, indexLists({"a", "b"})});
  c.push_back({"IndexWrongVersion", 0, "\"name\":\"a\"", {"db", "list", "--db", "@db"},
               dbThen([](const fs::path& db) {
                 json j = json::parse(test::slurp(db / "index.json"));
                 j["version"] = 99;
                 test::writeBytes(db / "index.json", j.dump());
               }),
               {"db/index.json"}, false, indexLists({"a", "b"})});
  c.push_back({"IndexStaleSize", 0, "\"broken\":false", {"db", "list", "--db", "@db"},
               dbThen([](const fs::path& db) {
                 json j = json::parse(test::slurp(db / "index.json"));
                 j["models"][1]["size"] = 12;
                 j["models"][1]["error"] = "stale";
                 test::writeBytes(db / "index.json", j.dump());
               }),
               {"db/index.json"}, false, [](const fs::path& dir) {
                 indexLists({"a", "b"})(dir);
                 EXPECT_EQ(test::slurp(dir / "db" / "index.json").find("stale"), std::string::npos);
               }});
  c.push_back({"IndexDeeplyNested", 0, "\"name\":\"a\"", {"db", "list", "--db", "@db"},
               dbThen([](const fs::path& db) {
                 test::writeBytes(db / "index.json", std::string(100000, '[') + std::string(100000, ']'));
               }),
               {"db/index.json"}, false, indexLists({"a", "b"})});
  c.push_back({"IndexIsAFolder", 0, "\"name\":\"b\"", {"db", "list", "--db", "@db"},
               dbThen([](const fs::path& db) {
                 fs::remove(db / "index.json");
                 fs::create_directories(db / "index.json" / "x");
               })});
  c.push_back({"DbBrokenModelIsListed", 0, "\"broken\":true", {"db", "list", "--db", "@db"},
               dbThen([](const fs::path& db) { test::writeBytes(db / "junk.glb", "not a model"); }),
               {"db/index.json"}});
  c.push_back({"DbListMissingFolder", 66, "no such model database folder", {"db", "list", "--db", "@nowhere"},
               files({})});
  c.push_back({"DbListOnAFile", 73, "not a folder", {"db", "list", "--db", "@file"}, files({{"file", "x"}})});
  c.push_back({"DbAddTruncatedModel", 65, "truncated", {"db", "add", "@m.glb", "--db", "@db"},
               withDb({{"m.glb", builtGlb().substr(0, 1000)}}, {{"a", builtGlb()}})});
  c.push_back({"DbAddTakenName", 64, "a model named \"a\" already exists",
               {"db", "add", "@m.glb", "--name", "a", "--db", "@db"},
               withDb({{"m.glb", handGlb()}}, {{"a", builtGlb()}})});
  c.push_back({"DbAddBadName", 64, "is not a valid model name", {"db", "add", "@m.glb", "--name", "../x", "--db", "@db"},
               withDb({{"m.glb", handGlb()}}, {{"a", builtGlb()}})});
  c.push_back({"DbRemoveUnknown", 64, "no model named \"zz\"", {"db", "remove", "zz", "--db", "@db"},
               withDb({}, {{"a", builtGlb()}})});
  c.push_back({"DbRenameTaken", 64, "already exists", {"db", "rename", "a", "b", "--db", "@db"},
               withDb({}, {{"a", builtGlb()}, {"b", handGlb()}})});
  c.push_back({"DbRenameInvalid", 64, "not a valid model name", {"db", "rename", "a", "x/y", "--db", "@db"},
               withDb({}, {{"a", builtGlb()}})});
  c.push_back({"DbRenameMissingFolder", 66, "no such model database folder",
               {"db", "rename", "a", "b", "--db", "@nowhere"}, files({})});

  // Command-line arguments.
  c.push_back({"UnknownCommand", 64, "unknown command 'frobnicate'", {"frobnicate"}, files({})});
  c.push_back({"UnknownOption", 64, "unknown option '--bogus'",
               {"segment", "@photo.png", "--part", "body=@s.png", "--bogus", "-o", "@out"}, files(k_photoAndScribble)});
  c.push_back({"UnknownDbSubcommand", 64, "unknown db subcommand 'drop'", {"db", "drop", "--db", "@db"},
               withDb({}, {{"a", builtGlb()}})});
  c.push_back({"MissingOutputValue", 64, "-o needs a value", {"render", "@m.glb", "-o"}, files({{"m.glb", builtGlb()}})});
  c.push_back({"MissingDbValue", 64, "--db needs a value", {"fit", "--target", "@t.png", "-o", "@o.glb", "--db"},
               files({{"t.png", goodTarget()}})});
  c.push_back({"MissingPartValue", 64, "--part needs a value", {"segment", "@photo.png", "--part"},
               files(k_photoAndScribble)});
  c.push_back({"SegmentIterationsNegative", 64, "--iterations must be an integer from 1 to 100",
               {"segment", "@photo.png", "--part", "body=@s.png", "--iterations", "-3", "-o", "@out"},
               files(k_photoAndScribble)});
  c.push_back({"BuildSectionsOutOfRange", 64, "model parameter out of range",
               {"build", "@photo.png", "--part", "body=@s.png", "--sections", "1", "-o", "@m.glb"},
               files(k_photoAndScribble)});
  c.push_back({"RenderSize0x0", 64, "--size takes WxH", {"render", "@m.glb", "-o", "@out.png", "--size", "0x0"},
               files({{"m.glb", builtGlb()}})});
  c.push_back({"RenderUnknownView", 64, "unknown view 'back'", {"render", "@m.glb", "-o", "@out.png", "--view", "back"},
               files({{"m.glb", builtGlb()}})});
  c.push_back(fitCase("FitSize0x0", 64, "--size takes WxH", {"--size", "0x0"}, goodTarget()));
  c.push_back(fitCase("FitEpsZero", 64, "--eps must be > 0", {"--eps", "0"}, goodTarget()));
  c.push_back(fitCase("FitEpsNegative", 64, "--eps must be > 0", {"--eps", "-0.001"}, goodTarget()));
  c.push_back(fitCase("FitStepZero", 64, "--step must be > 0", {"--step", "0"}, goodTarget()));
  c.push_back(fitCase("FitStepNegative", 64, "--step must be > 0", {"--step", "-1e-5"}, goodTarget()));
  c.push_back(fitCase("FitIterationsNegative", 64, "--iterations must be an integer from 0 to 1000000", {"--iterations", "-1"},
                      goodTarget()));
  c.push_back(fitCase("FitUnknownMethod", 64, "unknown method 'newton'", {"--method", "newton"}, goodTarget()));
  c.push_back(fitCase("FitTargetEmpty", 65, "target mask is empty (no inside pixel)", {}, maskPng(60, 40, false)));
  c.push_back(fitCase("FitTargetAllForeground", 65, "target mask is all inside", {}, maskPng(60, 40, true)));
  c.push_back({"FitEmptyDatabase", 65, "has no models",
               {"fit", "--db", "@db", "--target", "@target.png", "-o", "@out.glb"},
               withDb({{"target.png", goodTarget()}, {"out.glb", "previous model"}}, {})});
  c.push_back({"FitOneModelDatabase", 65, "has one model: fitting blend weights needs at least 2",
               {"fit", "--db", "@db", "--target", "@target.png", "-o", "@out.glb"},
               withDb({{"target.png", goodTarget()}, {"out.glb", "previous model"}}, {{"a", builtGlb()}})});
  c.push_back({"FitBrokenDatabaseModel", 65, "database model 'junk'",
               {"fit", "--db", "@db", "--target", "@target.png", "-o", "@out.glb"},
               withDb({{"target.png", goodTarget()}, {"out.glb", "previous model"}},
                      {{"a", builtGlb()}, {"b", handGlb()}, {"junk", "not a model"}})});
  c.push_back({"EditTwoArguments", 64, "edit takes one", {"edit", "@a", "@b"}, files({{"a", "x"}, {"b", "y"}})});
  return c;
}

// ---- issue 8: outputs that are not regular files, links, limits, loops, names, stdout -------------------------

// Setup steps that make special files in the case folder (never in /dev).
std::function<void(const fs::path&)> fifoAt(std::string rel) {
  return [rel = std::move(rel)](const fs::path& dir) {
    fs::create_directories((dir / rel).parent_path());
    ASSERT_EQ(::mkfifo((dir / rel).c_str(), 0644), 0) << std::strerror(errno);
  };
}
// A character device with the numbers of /dev/null; skips the case where mknod is not allowed (not root).
std::function<void(const fs::path&)> deviceAt(std::string rel) {
  return [rel = std::move(rel)](const fs::path& dir) {
    if (::mknod((dir / rel).c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0)
      GTEST_SKIP() << "mknod is not allowed here (" << std::strerror(errno) << "): no device node to test with";
  };
}
std::function<void(const fs::path&)> socketAt(std::string rel) {
  return [rel = std::move(rel)](const fs::path& dir) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    const std::string path = (dir / rel).string();
    ASSERT_LT(path.size(), sizeof addr.sun_path);
    std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
    ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0) << std::strerror(errno);
    ::close(fd);  // the socket file stays
  };
}
std::function<void(const fs::path&)> linkAt(std::string rel, std::string target) {
  return [rel = std::move(rel), target = std::move(target)](const fs::path& dir) {
    fs::create_directories((dir / rel).parent_path());
    fs::create_symlink(target, dir / rel);
  };
}
// Two links pointing at each other: rel -> rel.loop -> rel.
std::function<void(const fs::path&)> loopAt(const std::string& rel) {
  return [rel](const fs::path& dir) {
    fs::create_directories((dir / rel).parent_path());
    fs::create_symlink(fs::path(rel).filename().string() + ".loop", dir / rel);
    fs::create_symlink(fs::path(rel).filename(), dir / (rel + ".loop"));
  };
}
std::function<void(const fs::path&)> chmodAt(std::string rel, fs::perms perms) {
  return [rel = std::move(rel), perms](const fs::path& dir) { fs::permissions(dir / rel, perms); };
}
// Runs every step in order (stops at a fatal failure or a skip).
std::function<void(const fs::path&)> steps(std::vector<std::function<void(const fs::path&)>> all) {
  return [all = std::move(all)](const fs::path& dir) {
    for (const auto& f : all) {
      f(dir);
      if (::testing::Test::HasFatalFailure() || ::testing::Test::IsSkipped()) return;
    }
  };
}
// The case folder open to "nobody", so only what a case seals refuses.
void openToAll(const fs::path& dir) { fs::permissions(dir, fs::perms::all); }

// A file of the same size as `path`, of other bytes, with the old modification time put back (utimensat).
void replaceInPlaceKeepingMtime(const fs::path& path) {
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  std::string garbage(static_cast<std::size_t>(st.st_size), 'g');
  test::writeBytes(path, garbage);
  const timespec times[2] = {st.st_atim, st.st_mtim};
  ASSERT_EQ(::utimensat(AT_FDCWD, path.c_str(), times, 0), 0);
}

// The index lists exactly `names`, each with the size and SHA-256 of its file now.
std::function<void(const fs::path&)> indexMatchesFolder(std::vector<std::string> names) {
  return [names = std::move(names)](const fs::path& dir) {
    indexLists(names)(dir);
    const json j = json::parse(test::slurp(dir / "db" / "index.json"), nullptr, false);
    ASSERT_TRUE(j.is_object());
    for (const json& m : j["models"]) {
      const std::string bytes = test::slurp(dir / "db" / m["file"].get<std::string>());
      EXPECT_EQ(m["size"], bytes.size()) << m["name"];
      EXPECT_EQ(m["sha256"], io::sha256Hex(std::string_view(bytes))) << m["name"];
    }
  };
}

const std::string kLongName = std::string(300, 'n');

void reliabilityCases(std::vector<Case>& c) {
  const Files photoScribble = k_photoAndScribble;
  auto photoAnd = [&](std::vector<std::function<void(const fs::path&)>> more) {
    more.insert(more.begin(), files(photoScribble));
    return steps(std::move(more));
  };
  const std::vector<std::string> buildArgs = {"build", "@photo.png", "--part", "body=@s.png", "-o"};
  auto build = [&](const std::string& out) {
    std::vector<std::string> a = buildArgs;
    a.push_back(out);
    return a;
  };
  auto modelAnd = [&](std::vector<std::function<void(const fs::path&)>> more) {
    more.insert(more.begin(), files({{"m.glb", builtGlb()}}));
    return steps(std::move(more));
  };
  auto fitArgs = [](const std::string& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> a = {"fit", "--db", "@db", "--target", "@target.png", "-o", out, "--iterations", "0"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  auto dbAnd = [&](Files extra, std::vector<std::function<void(const fs::path&)>> more) {
    more.insert(more.begin(), withDb(std::move(extra), {{"a", builtGlb()}, {"b", handGlb()}}));
    return steps(std::move(more));
  };
  const Files oldOutputs = {{"out/body_mask.png", "old mask"},
                            {"out/body_texture.png", "old texture"},
                            {"out/contours.json", "{\"old\": true}"},
                            {"out/notes.txt", "the user's own file"}};

  // Class 5: an -o that exists and is not a regular file is refused before any work (exit 73), never replaced.
  c.push_back({"RenderOutputIsAFifo", 73, "exists and is not a regular file", {"render", "@m.glb", "-o", "@out.png"},
               modelAnd({fifoAt("out.png")})});
  c.push_back({"RenderOutputIsADeviceNode", 73, "exists and is not a regular file",
               {"render", "@m.glb", "-o", "@null"}, modelAnd({deviceAt("null")})});
  c.push_back({"RenderOutputIsASocket", 73, "exists and is not a regular file", {"render", "@m.glb", "-o", "@sock"},
               modelAnd({socketAt("sock")})});
  c.push_back({"BuildOutputIsAFifo", 73, "exists and is not a regular file", build("@m.glb"),
               photoAnd({fifoAt("m.glb")})});
  c.push_back({"BuildOutputIsADeviceNode", 73, "exists and is not a regular file", build("@null"),
               photoAnd({deviceAt("null")})});
  c.push_back({"FitOutputIsAFifo", 73, "exists and is not a regular file", fitArgs("@out.fifo"),
               dbAnd({{"target.png", goodTarget()}}, {fifoAt("out.fifo")})});
  c.push_back({"SegmentOutputIsAFifo", 73, "exists and is not a folder", segmentArgs("@photo.png"),
               photoAnd({fifoAt("out")})});
  c.push_back({"SegmentOutputIsADeviceNode", 73, "exists and is not a folder", segmentArgs("@photo.png"),
               photoAnd({deviceAt("out")})});
  c.push_back({"SegmentOutputFileIsAFifo", 73, "body_mask.png exists and is not a regular file",
               segmentArgs("@photo.png"), photoAnd({files(oldOutputs), [](const fs::path& d) {
                 fs::remove(d / "out" / "body_mask.png");
                 ASSERT_EQ(::mkfifo((d / "out" / "body_mask.png").c_str(), 0644), 0);
               }})});
  c.push_back({"SegmentOutputFileIsAFolder", 73, "contours.json exists and is not a regular file",
               segmentArgs("@photo.png"), photoAnd({files({{"out/contours.json/inside", "x"}})})});
  c.push_back({"SegmentOutputFileIsALink", 73, "body_texture.png exists and is not a regular file",
               segmentArgs("@photo.png"),
               photoAnd({files({{"keep.png", "kept"}}), linkAt("out/body_texture.png", "../keep.png")})});
  // -o equal to an input (also through a link): refused as a usage error, the input untouched.
  c.push_back({"RenderOutputIsTheModel", 64, "is also an input", {"render", "@m.glb", "-o", "@m.glb"}, modelAnd({})});
  c.push_back({"RenderOutputLinksToTheModel", 64, "is also an input", {"render", "@m.glb", "-o", "@out.png"},
               modelAnd({linkAt("out.png", "m.glb")})});
  c.push_back({"BuildOutputIsThePhoto", 64, "is also an input", build("@photo.png"), photoAnd({})});
  c.push_back({"BuildOutputIsTheScribble", 64, "is also an input", build("@s.png"), photoAnd({})});
  c.push_back({"FitOutputIsTheTarget", 64, "is also an input", fitArgs("@target.png"),
               dbAnd({{"target.png", goodTarget()}}, {})});
  c.push_back({"SegmentOutputWouldOverwriteTheScribble", 64, "would overwrite the input",
               {"segment", "@photo.png", "--part", "body=@out/body_mask.png", "-o", "@out"},
               files({{"photo.png", samplePhoto()}, {"out/body_mask.png", sampleScribble()}})});
  // Links as -o: followed when they lead to a regular file (partial_failure_test checks that); refused when they
  // dangle or loop.
  c.push_back({"RenderOutputDanglingLink", 73, "symbolic link to a missing file",
               {"render", "@m.glb", "-o", "@out.png"}, modelAnd({linkAt("out.png", "gone/missing.png")})});
  c.push_back({"RenderOutputLinkLoop", 73, "symbolic link loop", {"render", "@m.glb", "-o", "@out.png"},
               modelAnd({loopAt("out.png")})});
  c.push_back({"SegmentOutputDanglingLink", 73, "symbolic link to a missing folder", segmentArgs("@photo.png"),
               photoAnd({linkAt("out", "gone")})});
  c.push_back({"SegmentOutputLinkLoop", 73, "cannot look it up", segmentArgs("@photo.png"), photoAnd({loopAt("out")})});
  // Neighbours: outputs in folders "nobody" may not write.
  c.push_back({"RenderOutputInReadOnlyFolder", 73, "is not writable", {"render", "@m.glb", "-o", "@ro/out.png"},
               modelAnd({files({{"ro/out.png", "previous picture"}}), openToAll,
                         chmodAt("ro", fs::perms::owner_read | fs::perms::owner_exec | fs::perms::others_read |
                                           fs::perms::others_exec)}),
               {}, true});
  c.push_back({"SegmentOutputInReadOnlyFolder", 73, "is not writable",
               {"segment", "@photo.png", "--part", "body=@s.png", "-o", "@ro/out"},
               photoAnd({files({{"ro/keep", "x"}}), openToAll,
                         chmodAt("ro", fs::perms::owner_read | fs::perms::owner_exec | fs::perms::others_read |
                                           fs::perms::others_exec)}),
               {}, true});
  c.push_back({"SegmentOutputFolderReadOnly", 73, "folder is not writable", segmentArgs("@photo.png"),
               photoAnd({files(oldOutputs), openToAll,
                         chmodAt("out", fs::perms::owner_read | fs::perms::owner_exec | fs::perms::others_read |
                                            fs::perms::others_exec)}),
               {}, true});

  // Class 6: stdout that cannot be written (/dev/full): exit 74, one line.
  const std::string full = "/dev/full";
  c.push_back({"DbListStdoutFull", 74, "cannot write to standard output: No space left on device",
               {"db", "list", "--db", "@db"}, dbAnd({}, {}), {}, false, nullptr, {}, {}, full});
  c.push_back({"HelpStdoutFull", 74, "cannot write to standard output", {"--help"}, files({}), {}, false, nullptr, {},
               {}, full});
  c.push_back({"RenderHelpStdoutFull", 74, "cannot write to standard output", {"render", "--help"}, files({}), {},
               false, nullptr, {}, {}, full});
  c.push_back({"VersionStdoutFull", 74, "cannot write to standard output", {"--version"}, files({}), {}, false,
               nullptr, {}, {}, full});
  // The work is done (the model is gone) but its report is lost: that is an I/O error too.
  c.push_back({"DbRemoveStdoutFull", 74, "cannot write to standard output", {"db", "remove", "a", "--db", "@db"},
               dbAnd({}, {}), {"db/a.glb", "db/index.json"}, false,
               [](const fs::path& dir) {
                 EXPECT_FALSE(fs::exists(dir / "db" / "a.glb"));
                 indexMatchesFolder({"b"})(dir);
               },
               {}, {}, full});

  // Class 7: the index is not trusted on size and mtime alone.
  c.push_back({"DbListModelReplacedInPlace", 0, "\"broken\":true", {"db", "list", "--db", "@db"},
               dbAnd({}, {[](const fs::path& d) { replaceInPlaceKeepingMtime(d / "db" / "b.glb"); }}),
               {"db/index.json"}, false, [](const fs::path& dir) {
                 indexMatchesFolder({"a", "b"})(dir);
                 const json j = json::parse(test::slurp(dir / "db" / "index.json"));
                 EXPECT_TRUE(j["models"][0]["error"].is_null());
                 EXPECT_TRUE(j["models"][1]["error"].is_string());
               }});
  c.push_back({"DbListModelTouchedNotChanged", 0, "\"broken\":false", {"db", "list", "--db", "@db"},
               dbAnd({}, {[](const fs::path& d) {
                 // Same bytes rewritten, mtime put back: the hash says it is the same model.
                 const std::string bytes = test::slurp(d / "db" / "a.glb");
                 struct stat st {};
                 ASSERT_EQ(::stat((d / "db" / "a.glb").c_str(), &st), 0);
                 test::writeBytes(d / "db" / "a.glb", bytes);
                 const timespec times[2] = {st.st_atim, st.st_mtim};
                 ASSERT_EQ(::utimensat(AT_FDCWD, (d / "db" / "a.glb").c_str(), times, 0), 0);
               }}),
               {"db/index.json"}, false, indexMatchesFolder({"a", "b"})});
  c.push_back({"DbListUnreadableModel", 0, "Permission denied", {"db", "list", "--db", "@db"},
               dbAnd({}, {openToAll, chmodAt("db/b.glb", fs::perms::none)}), {"db/index.json"}, true});
  c.push_back({"FitUnreadableModel", 65, "database model 'b'", fitArgs("@out.glb"),
               dbAnd({{"target.png", goodTarget()}, {"out.glb", "previous model"}},
                     {openToAll, chmodAt("db/b.glb", fs::perms::none)}),
               {"db/index.json"}, true});
  c.push_back({"DbAddNextToUnreadableModel", 0, "\"name\":\"c\"", {"db", "add", "@m.glb", "--name", "c", "--db", "@db"},
               dbAnd({{"m.glb", builtGlb()}}, {openToAll, chmodAt("db", fs::perms::all), chmodAt("db/.lock", fs::perms::all),
                                              chmodAt("db/b.glb", fs::perms::none)}),
               {"db/index.json", "db/c.glb"}, true, [](const fs::path& dir) {
                 EXPECT_EQ(test::slurp(dir / "db" / "c.glb"), builtGlb());
                 const json j = json::parse(test::slurp(dir / "db" / "index.json"));
                 ASSERT_EQ(j["models"].size(), 3u);
                 EXPECT_EQ(j["models"][1]["name"], "b");
                 EXPECT_TRUE(j["models"][1]["unreadable"].get<bool>());
               }});

  // Class 8: writes past `ulimit -f` fail with EFBIG (SIGXFSZ ignored): exit 74, no temporary, no new folder.
  const std::vector<std::pair<int, rlim_t>> fsize = {{RLIMIT_FSIZE, 4096}};
  const std::string efbig = "File too large";
  c.push_back({"SegmentFileSizeLimitNewFolder", 74, efbig, segmentArgs("@photo.png"), photoAnd({}), {}, false,
               nullptr, fsize});
  c.push_back({"SegmentFileSizeLimitExistingFolder", 74, efbig, segmentArgs("@photo.png"), photoAnd({files(oldOutputs)}),
               {}, false, nullptr, fsize});
  c.push_back({"BuildFileSizeLimit", 74, efbig, build("@m.glb"), photoAnd({files({{"m.glb", "previous model"}})}), {},
               false, nullptr, fsize});
  c.push_back({"RenderFileSizeLimit", 74, efbig, {"render", "@m.glb", "-o", "@out.png", "--size", "400x300"},
               modelAnd({files({{"out.png", "previous picture"}})}), {}, false, nullptr, fsize});
  c.push_back({"DbAddFileSizeLimit", 74, efbig, {"db", "add", "@m.glb", "--db", "@db"}, dbAnd({{"m.glb", builtGlb()}}, {}),
               {}, false, nullptr, fsize});
  c.push_back({"DbAddFileSizeLimitNewDatabase", 74, efbig, {"db", "add", "@m.glb", "--db", "@new/db"},
               modelAnd({}), {}, false, nullptr, fsize});
  c.push_back({"FitFileSizeLimit", 74, efbig, fitArgs("@out.glb"),
               dbAnd({{"target.png", goodTarget()}, {"out.glb", "previous model"}}, {}), {}, false, nullptr, fsize});
  c.push_back({"DefaultPipelineFileSizeLimit", 74, efbig, {}, files({}), {}, false, nullptr, fsize});

  // Class 13: symbolic link loops and folders that cannot be searched: exit 66, one line, never "internal error".
  c.push_back({"EditSymlinkLoop", 66, "cannot read: Too many levels of symbolic links", {"edit", "@p.png"},
               loopAt("p.png")});
  c.push_back({"EditInsideLoopFolder", 66, "cannot read", {"edit", "@loop/p.fishproj"}, loopAt("loop")});
  c.push_back({"EditUnderUnreadableFolder", 66, "cannot read: Permission denied", {"edit", "@sealed/photo.png"},
               steps({files({{"sealed/photo.png", samplePhoto()}}), openToAll, chmodAt("sealed", fs::perms::none)}),
               {}, true});
  c.push_back({"SegmentPhotoSymlinkLoop", 66, "photo.png: cannot read: Too many levels of symbolic links", segmentArgs("@photo.png"),
               steps({files({{"s.png", sampleScribble()}}), loopAt("photo.png")})});
  c.push_back({"SegmentScribbleSymlinkLoop", 66, "s.png: cannot read: Too many levels of symbolic links", segmentArgs("@photo.png"),
               steps({files({{"photo.png", samplePhoto()}}), loopAt("s.png")})});
  c.push_back({"RenderModelSymlinkLoop", 66, "Too many levels of symbolic links", {"render", "@m.glb", "-o", "@out.png"},
               loopAt("m.glb")});
  c.push_back({"RenderModelUnderUnreadableFolder", 66, "Permission denied",
               {"render", "@sealed/m.glb", "-o", "@out.png"},
               steps({files({{"sealed/m.glb", builtGlb()}}), openToAll, chmodAt("sealed", fs::perms::none)}), {}, true});
  c.push_back({"DbAddModelSymlinkLoop", 66, "Too many levels of symbolic links", {"db", "add", "@m.glb", "--db", "@db"},
               dbAnd({}, {loopAt("m.glb")})});
  c.push_back({"DbListFolderSymlinkLoop", 66, "Too many levels of symbolic links", {"db", "list", "--db", "@db"},
               loopAt("db")});
  c.push_back({"DbAddFolderSymlinkLoop", 73, "Too many levels of symbolic links", {"db", "add", "@m.glb", "--db", "@db"},
               modelAnd({loopAt("db")})});
  c.push_back({"DbListUnderUnreadableFolder", 66, "Permission denied", {"db", "list", "--db", "@sealed/db"},
               steps({files({{"sealed/db/a.glb", builtGlb()}}), openToAll, chmodAt("sealed", fs::perms::none)}), {},
               true});
  c.push_back({"FitTargetSymlinkLoop", 66, "target.png: cannot read: Too many levels of symbolic links", fitArgs("@out.glb"), dbAnd({}, {loopAt("target.png")})});
  c.push_back({"FitDatabaseSymlinkLoop", 66, "Too many levels of symbolic links", fitArgs("@out.glb"),
               steps({files({{"target.png", goodTarget()}}), loopAt("db")})});
  c.push_back({"FitWeightsSymlinkLoop", 66, "w.json", fitArgs("@out.glb", {"--weights", "@w.json"}),
               dbAnd({{"target.png", goodTarget()}}, {loopAt("w.json")})});

  // Class 14: names that are not UTF-8 never break JSON output; such files are not models of the database.
  const std::string bad = "\xff\xfe";
  c.push_back({"DbListNonUtf8ModelName", 0, "\"name\":\"b\"", {"db", "list", "--db", "@db"},
               dbAnd({}, {[bad](const fs::path& d) { test::writeBytes(d / "db" / (bad + ".glb"), builtGlb()); }}),
               {"db/index.json"}, false, indexMatchesFolder({"a", "b"})});
  c.push_back({"DbListControlCharacterName", 0, "\"name\":\"b\"", {"db", "list", "--db", "@db"},
               dbAnd({}, {[](const fs::path& d) { test::writeBytes(d / "db" / "line\nbreak.glb", builtGlb()); }}),
               {"db/index.json"}, false, indexMatchesFolder({"a", "b"})});
  c.push_back({"DbListNonUtf8FolderPath", 0, "\xef\xbf\xbd", {"db", "list", "--db", "@db" + bad},
               [bad](const fs::path& d) {
                 fs::create_directories(d / ("db" + bad));
                 test::writeBytes(d / ("db" + bad) / "a.glb", builtGlb());
               },
               {"db" + bad + "/index.json", "db" + bad + "/.lock"}});
  c.push_back({"DbAddNonUtf8FileName", 0, "\"name\":\"_", {"db", "add", "@" + bad + ".glb", "--db", "@db"},
               dbAnd({{bad + ".glb", builtGlb()}}, {}), {"db/index.json", "db/__.glb"}});
  c.push_back({"DbRemoveNonUtf8Name", 64, "no model named", {"db", "remove", bad, "--db", "@db"},
               dbAnd({}, {[bad](const fs::path& d) { test::writeBytes(d / "db" / (bad + ".glb"), builtGlb()); }}),
               {"db/index.json"}});
  c.push_back({"FitNonUtf8ModelName", 0, "\"weights\":{\"a\"", fitArgs("@out.glb"),
               dbAnd({{"target.png", goodTarget()}},
                     {[bad](const fs::path& d) { test::writeBytes(d / "db" / (bad + ".glb"), builtGlb()); }}),
               {"out.glb", "db/index.json"}});

  // Class 15: names too long, out of memory: documented codes, one plain line.
  c.push_back({"RenderOutputNameTooLong", 73, "name too long", {"render", "@m.glb", "-o", "@" + kLongName + ".png"},
               modelAnd({})});
  c.push_back({"BuildOutputNameTooLong", 73, "name too long", build("@" + kLongName + ".glb"), photoAnd({})});
  c.push_back({"SegmentOutputNameTooLong", 73, "File name too long",
               {"segment", "@photo.png", "--part", "body=@s.png", "-o", "@" + kLongName}, photoAnd({})});
  c.push_back({"DbAddDatabaseNameTooLong", 73, "File name too long", {"db", "add", "@m.glb", "--db", "@" + kLongName},
               modelAnd({})});
  // No threads (RLIMIT_NPROC 1 as "nobody": OpenCV's thread pool cannot start one): 71 with one line.
  c.push_back({"SegmentCannotStartThreads", 71, "cannot start a thread", segmentArgs("@photo.png"),
               photoAnd({openToAll}), {}, true, nullptr, {{RLIMIT_NPROC, 1}}});
  c.push_back({"RenderModelNameTooLong", 66, "File name too long", {"render", "@" + kLongName + ".glb", "-o", "@o.png"},
               files({})});

  // Class 16: the no-argument default.
  c.push_back({"DefaultSampleFolderMissing", 66, "no such file", {}, files({}), {}, false, nullptr, {},
               {{"FISHMODEL_SAMPLE_DIR", "@nowhere"}}});
  c.push_back({"DefaultSampleWithoutScribble", 66, "scribble_body.png", {}, files({{"sample/photo.png", samplePhoto()}}),
               {}, false, nullptr, {}, {{"FISHMODEL_SAMPLE_DIR", "@sample"}}});
  c.push_back({"DefaultSamplePhotoCorrupt", 65, "not an image", {},
               files({{"sample/photo.png", "garbage"}, {"sample/scribble_body.png", sampleScribble()}}), {}, false,
               nullptr, {}, {{"FISHMODEL_SAMPLE_DIR", "@sample"}}});

  // Class 2 neighbours: the database lock file and folder.
  c.push_back({"DbAddLockIsAFolder", 73, "cannot lock: it is a folder", {"db", "add", "@m.glb", "--db", "@db"},
               dbAnd({{"m.glb", builtGlb()}}, {[](const fs::path& d) {
                 fs::remove(d / "db" / ".lock");
                 fs::create_directories(d / "db" / ".lock" / "x");
               }})});
  c.push_back({"DbRemoveLockIsAFolder", 73, "cannot lock: it is a folder", {"db", "remove", "a", "--db", "@db"},
               dbAnd({}, {[](const fs::path& d) {
                 fs::remove(d / "db" / ".lock");
                 fs::create_directories(d / "db" / ".lock");
               }})});
  c.push_back({"DbListLockIsAFolder", 0, "\"name\":\"b\"", {"db", "list", "--db", "@db"},
               dbAnd({}, {[](const fs::path& d) {
                 fs::remove(d / "db" / ".lock");
                 fs::create_directories(d / "db" / ".lock");
               }})});
  c.push_back({"DbAddLockIsALink", 73, "cannot lock: it is a symbolic link", {"db", "add", "@m.glb", "--db", "@db"},
               dbAnd({{"m.glb", builtGlb()}, {"elsewhere", "x"}}, {[](const fs::path& d) {
                 fs::remove(d / "db" / ".lock");
                 fs::create_symlink(d / "elsewhere", d / "db" / ".lock");
               }})});
  c.push_back({"DbAddOntoAFile", 73, "not a folder", {"db", "add", "@m.glb", "--db", "@file"},
               modelAnd({files({{"file", "x"}})})});
  c.push_back({"DbAddReadOnlyDatabase", 73, "cannot lock: Permission denied", {"db", "add", "@m.glb", "--db", "@db"},
               dbAnd({{"m.glb", builtGlb()}},
                     {openToAll, chmodAt("db", fs::perms::owner_read | fs::perms::owner_exec | fs::perms::others_read |
                                                   fs::perms::others_exec),
                      chmodAt("db/.lock", fs::perms::owner_read | fs::perms::others_read)}),
               {}, true});

  // Class 1: a later part that fails leaves an existing output folder exactly as it was.
  {
    LabelMap inside(kSampleW, kSampleH);
    for (int x = 250; x < 300; ++x) inside.set(x, 128, Label::Foreground);  // inside the body: nothing left for it
    c.push_back({"SegmentLatePartFailsKeepsFolder", 65, "dorsal",
                 {"segment", "@photo.png", "--part", "body=@s.png", "--part", "dorsal=@inside.png", "-o", "@out"},
                 photoAnd({files(oldOutputs), files({{"inside.png", toString(seg::encodeScribble(inside))}})})});
  }
}

const std::vector<Case>& cases() {
  static const std::vector<Case> c = [] {
    std::vector<Case> all = catalogue();
    reliabilityCases(all);
    return all;
  }();
  return c;
}

// ---- the test -------------------------------------------------------------------------------------------------

class Catalogue : public ::testing::TestWithParam<std::size_t> {};

TEST_P(Catalogue, Case) {
  const Case& c = cases()[GetParam()];
  if (test::asanCannotHonour(c.limits)) GTEST_SKIP() << "address-space or process limits under ASan";
  // Named by number: a needle must not match the folder's name in a message.
  const fs::path scratch = test::freshScratch("bad_input_" + std::to_string(GetParam()));
  const fs::path dir = scratch / "case";
  fs::create_directories(dir);
  ASSERT_NO_FATAL_FAILURE(c.setup(dir));
  if (::testing::Test::IsSkipped()) return;
  const test::FolderSnapshot before = test::snapshotFolder(dir);
  const std::uint64_t inputBytes = test::folderBytes(dir);

  const std::vector<std::string> args = test::caseArgs(c.args, dir);
  test::ChildOptions opt;
  opt.asNobody = c.asNobody;
  opt.cwd = dir;  // the no-argument default writes ./fishmodel-sample
  opt.limits = c.limits;
  opt.stdoutPath = c.stdoutPath;
  for (const auto& [k, v] : c.env) opt.env.emplace_back(k, test::caseArgs({v}, dir).front());
  const test::ChildResult r = test::runFishmodel(args, scratch, opt);
  if (std::getenv("FISH_CATALOGUE_VERBOSE"))
    std::fprintf(stderr, "%s: exit %d, peak RSS %ld KiB: %s", c.name.c_str(), r.status, r.maxRssKb,
                 (r.err.empty() ? r.out.substr(0, 300) + "\n" : r.err).c_str());

  test::expectOutcome(r, c.code, c.needle);
  test::expectSameFolder(before, test::snapshotFolder(dir), c.mayChange);
  test::expectPeakRssWithinBudget(r, inputBytes);
  if (c.check) c.check(dir);
  std::error_code ec;
  fs::remove_all(scratch, ec);
}

INSTANTIATE_TEST_SUITE_P(BadInput, Catalogue, ::testing::Range<std::size_t>(0, cases().size()),
                         [](const ::testing::TestParamInfo<std::size_t>& info) { return cases()[info.param].name; });

TEST(CatalogueSize, AtLeastFortyFiveCasesWithUniqueNames) {
  EXPECT_GE(cases().size(), 45u);
  std::set<std::string> names;
  for (const Case& c : cases()) EXPECT_TRUE(names.insert(c.name).second) << c.name;
}

}  // namespace
