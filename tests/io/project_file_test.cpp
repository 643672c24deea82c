#include "io/project_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "geom/error.h"
#include "io/base64.h"
#include "io/sha256.h"
#include "io_test_project.h"
#include "io_test_util.h"
#include "support/test_support.h"
#include "seg/image_io.h"

namespace fish::io {
namespace {

using json = nlohmann::json;
using test::makeFullProject;
using test::ScratchDir;
using fish::test::expectError;

// The parse error for `text`: must be a DataErr whose single-line message names the file and contains `needle`.
void expectDataErr(const std::string& text, const std::string& needle) {
  try {
    parseProject(text, "case.fishproj");
    ADD_FAILURE() << "parsed without error; expected a message containing '" << needle << "'";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.code(), ExitCode::DataErr) << msg;
    EXPECT_EQ(msg.rfind("case.fishproj: ", 0), 0u) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_NE(msg.find(needle), std::string::npos) << "'" << needle << "' not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "non-fish exception: " << e.what();
  }
}

json validJson() { return json::parse(serializeProject(makeFullProject())); }

std::string pngB64(const std::vector<std::uint8_t>& png) { return base64Encode(png); }

// ---------------------------------------------------------------------------------------------------------------
// Round trips

TEST(ProjectFile, SerializeParseRoundTripKeepsEveryField) {
  const Project p = makeFullProject();
  const Project back = parseProject(serializeProject(p), "mem");
  EXPECT_EQ(back.photoPath, p.photoPath);
  EXPECT_EQ(back.photo, p.photo);
  EXPECT_EQ(back.segmentation, p.segmentation);
  for (Part part : kAllParts) {
    SCOPED_TRACE(std::string(partName(part)));
    EXPECT_EQ(back.part(part).baseLabels, p.part(part).baseLabels);
    EXPECT_EQ(back.part(part).strokes, p.part(part).strokes);
    EXPECT_EQ(back.part(part).mask, p.part(part).mask);
    EXPECT_EQ(back.part(part).contour, p.part(part).contour);
    EXPECT_EQ(back.part(part).texture, p.part(part).texture);
  }
  EXPECT_TRUE(back == p);
}

TEST(ProjectFile, SaveLoadRoundTrip) {
  ScratchDir dir;
  const Project p = makeFullProject();
  saveProject(p, dir / "fish.fishproj");
  EXPECT_TRUE(loadProject(dir / "fish.fishproj") == p);
  // Saving again replaces the file (atomically) and leaves nothing else behind.
  Project q = p;
  q.segmentation.iterations = 3;
  q.part(Part::Dorsal) = PartState{};
  saveProject(q, dir / "fish.fishproj");
  EXPECT_TRUE(loadProject(dir / "fish.fishproj") == q);
  EXPECT_EQ(test::listDir(dir.path()), std::set<std::string>{"fish.fishproj"});
}

TEST(ProjectFile, MinimalProjectRoundTrips) {
  Project p;
  p.photo = Image(3, 2, 3, 77);
  EXPECT_TRUE(parseProject(serializeProject(p), "mem") == p);
}

TEST(ProjectFile, FileLayoutMatchesTheDocumentedFormat) {
  const Project p = makeFullProject();
  json j = json::parse(serializeProject(p));
  EXPECT_EQ(j["format"], "fishmodel-project");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["photo"]["width"], test::k_photoW);
  EXPECT_EQ(j["photo"]["height"], test::k_photoH);
  auto png = base64Decode(j["photo"]["png"].get<std::string>());
  ASSERT_TRUE(png);
  EXPECT_EQ(j["photo"]["sha256"], sha256Hex(*png));
  EXPECT_EQ(j["segmentation"]["iterations"], 17);
  EXPECT_EQ(j["parts"].size(), static_cast<std::size_t>(kPartCount));
  const json& body = j["parts"]["body"];
  EXPECT_EQ(body["strokes"][0]["kind"], "foreground");
  EXPECT_EQ(body["strokes"][1]["kind"], "background");
  EXPECT_EQ(body["strokes"][2]["kind"], "erase");
  auto mask = base64Decode(body["mask"].get<std::string>());
  ASSERT_TRUE(mask);
  EXPECT_EQ(seg::decodeMask(*mask, "mask"), p.part(Part::Body).mask);
  auto tex = base64Decode(body["texture"].get<std::string>());
  ASSERT_TRUE(tex);
  Image texture = seg::decodePng(*tex, "texture");
  EXPECT_EQ(texture.channels, 4);
  EXPECT_EQ(texture, p.part(Part::Body).texture);
  EXPECT_EQ(body["contour"][0], json::array({p.part(Part::Body).contour[0].x, p.part(Part::Body).contour[0].y}));
}

TEST(ProjectFile, PartsAndPartFieldsMayBeOmitted) {
  json j = validJson();
  j["parts"].erase("dorsal");
  j["parts"]["body"] = json::object();
  j["parts"]["anal"].erase("strokes");
  j["parts"]["anal"]["texture"] = nullptr;
  Project expect = makeFullProject();
  expect.part(Part::Dorsal) = PartState{};
  expect.part(Part::Body) = PartState{};
  expect.part(Part::Anal).strokes.clear();
  expect.part(Part::Anal).texture = Image{};
  EXPECT_TRUE(parseProject(j.dump(), "mem") == expect);
}

TEST(ProjectFile, NonUtf8PhotoPathStillSaves) {
  Project p = makeFullProject();
  p.photoPath = "bad\xff\xfe.png";
  Project back = parseProject(serializeProject(p), "mem");
  EXPECT_EQ(back.photo, p.photo);
  EXPECT_EQ(back.photoPath.substr(0, 3), "bad");
}

// ---------------------------------------------------------------------------------------------------------------
// Refused at save time: a project that could not be loaded back is a bug in the caller.

TEST(ProjectFile, SerializeRefusesInconsistentProjects) {
  auto expectSoftware = [](const Project& p, const std::string& needle) {
    try {
      serializeProject(p);
      ADD_FAILURE() << "serialized; expected '" << needle << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::Software) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectSoftware(Project{}, "no photo");
  Project p = makeFullProject();
  p.part(Part::Caudal).strokes[0].radius = std::numeric_limits<float>::quiet_NaN();
  expectSoftware(p, "radius");
  p = makeFullProject();
  p.part(Part::Caudal).mask = Mask(5, 5);
  expectSoftware(p, "caudal mask");
  p = makeFullProject();
  p.segmentation.iterations = 0;
  expectSoftware(p, "iterations");
  p = makeFullProject();
  p.part(Part::Body).contour.push_back({test::k_photoW, 0});
  expectSoftware(p, "contour");
}

// ---------------------------------------------------------------------------------------------------------------
// Malformed files: each is a DataErr naming the problem.

TEST(ProjectFileMalformed, NotJson) {
  expectDataErr("", "not valid JSON");
  expectDataErr("{not json", "not valid JSON");
  expectDataErr("{\"format\": \"fishmodel-project\",}", "not valid JSON");
  expectDataErr("\xff\xfe{}", "not valid JSON");
  expectDataErr("[1, 2, 3]", "not a project file");
  expectDataErr("42", "not a project file");
}

TEST(ProjectFileMalformed, SyntaxErrorsSayWhere) {
  json j = validJson();
  std::string text = j.dump();
  std::size_t at = text.find("\"iterations\":17");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 15, "\"iterations\":17x");
  expectDataErr(text, "not valid JSON at segmentation.iterations");
  text = j.dump();
  at = text.find("\"contour\":[[");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 12, "@");  // inside the first point of the first contour (parts are sorted: adipose first)
  expectDataErr(text, "not valid JSON at parts.adipose.contour[0][0]");
}

// Nesting a million levels deep must be an error, not a stack overflow (in parsing, checking or destruction).
TEST(ProjectFileMalformed, DeepNesting) {
  const std::size_t depth = 200000;  // far past any recursion a default stack survives
  expectDataErr(std::string(depth, '[') + std::string(depth, ']'), "not a project file");
  json j = validJson();
  std::string text = j.dump();
  std::size_t at = text.find("\"contour\":[");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 11, std::string(depth, '[') + std::string(depth, ']') + ",");
  expectDataErr(text, "contour[0] must be a pixel");
  std::string deepObject;
  for (std::size_t i = 0; i < depth / 10; ++i) deepObject += "{\"a\":";
  deepObject += "1" + std::string(depth / 10, '}');
  j = validJson();
  text = j.dump();
  at = text.find("\"photo_path\":");
  text.insert(at + 13, deepObject + ",\"unused\":");
  expectDataErr(text, "unknown field \"unused\"");  // valid JSON: the deep object is built, checked and freed
}

TEST(ProjectFileMalformed, Truncated) {
  const std::string text = serializeProject(makeFullProject());
  for (std::size_t len : {std::size_t{1}, text.size() / 3, text.size() / 2, text.size() - 3})
    expectDataErr(text.substr(0, len), "not valid JSON");
}

TEST(ProjectFileMalformed, FormatAndVersion) {
  json j = validJson();
  j["format"] = "some-other-tool";
  expectDataErr(j.dump(), "not a fishmodel project");
  j.erase("format");
  expectDataErr(j.dump(), "format is missing");
  j = validJson();
  j["version"] = 2;
  expectDataErr(j.dump(), "unsupported version 2");
  j["version"] = 0;
  expectDataErr(j.dump(), "unsupported version 0");
  j["version"] = "1";
  expectDataErr(j.dump(), "version must be an integer");
  j["version"] = 1.5;
  expectDataErr(j.dump(), "version must be an integer");
  j.erase("version");
  expectDataErr(j.dump(), "version is missing");
}

TEST(ProjectFileMalformed, TopLevelFields) {
  json j = validJson();
  j.erase("photo");
  expectDataErr(j.dump(), "photo is missing");
  j = validJson();
  j["photo"] = nullptr;
  expectDataErr(j.dump(), "photo must be an object");
  j = validJson();
  j["photo_path"] = 5;
  expectDataErr(j.dump(), "photo_path must be a string");
  j = validJson();
  j["extra"] = true;
  expectDataErr(j.dump(), "unknown field \"extra\"");
  j = validJson();
  j.erase("parts");
  expectDataErr(j.dump(), "parts is missing");
  j = validJson();
  j["parts"] = json::array();
  expectDataErr(j.dump(), "parts must be an object");
}

TEST(ProjectFileMalformed, TamperedPhotoBytes) {
  json j = validJson();
  auto png = *base64Decode(j["photo"]["png"].get<std::string>());
  png[png.size() / 2] ^= 0x40;  // one flipped bit in the compressed pixels
  j["photo"]["png"] = pngB64(png);
  expectDataErr(j.dump(), "photo data corrupted");
  // A photo replaced wholesale (valid PNG, different pixels) is caught the same way.
  j = validJson();
  j["photo"]["png"] = pngB64(seg::encodePng(Image(test::k_photoW, test::k_photoH, 3, 9)));
  expectDataErr(j.dump(), "photo data corrupted");
}

TEST(ProjectFileMalformed, PhotoFields) {
  json j = validJson();
  j["photo"]["sha256"] = "abc";
  expectDataErr(j.dump(), "photo.sha256 must be 64 hexadecimal digits");
  j = validJson();
  j["photo"]["png"] = "not base64!";
  expectDataErr(j.dump(), "photo.png is not valid base64");
  j = validJson();
  j["photo"]["png"] = nullptr;
  expectDataErr(j.dump(), "photo.png is missing");
  j = validJson();
  j["photo"]["width"] = 25;
  expectDataErr(j.dump(), "photo.png is 24x16, expected 25x16");
  j["photo"]["width"] = -1;
  expectDataErr(j.dump(), "photo.width must be an integer");
  j["photo"]["width"] = 1e12;
  expectDataErr(j.dump(), "photo.width must be an integer");
  j = validJson();
  j["photo"]["width"] = 10000;  // each side within 16384, together 100 megapixels
  j["photo"]["height"] = 10000;
  expectDataErr(j.dump(), "photo is 10000x10000, more than 50000000 pixels");
  j["photo"]["width"] = 16385;  // a side GL cannot draw as a texture
  j["photo"]["height"] = 2;
  expectDataErr(j.dump(), "photo.width must be an integer in 1..16384, got 16385");
  // A valid, correctly hashed photo that is not RGB.
  j = validJson();
  auto rgba = seg::encodePng(Image(test::k_photoW, test::k_photoH, 4, 200));
  j["photo"]["png"] = pngB64(rgba);
  j["photo"]["sha256"] = sha256Hex(rgba);
  expectDataErr(j.dump(), "RGB");
  // Not a PNG at all (a few bytes of text), correctly hashed.
  j = validJson();
  std::vector<std::uint8_t> junk = {'h', 'e', 'l', 'l', 'o'};
  j["photo"]["png"] = pngB64(junk);
  j["photo"]["sha256"] = sha256Hex(junk);
  expectDataErr(j.dump(), "photo.png");
}

TEST(ProjectFileMalformed, ImagesOfTheWrongSize) {
  json j = validJson();
  j["parts"]["body"]["mask"] = pngB64(seg::encodePng(Mask(10, 10, 255)));
  expectDataErr(j.dump(), "parts.body.mask is 10x10, expected 24x16");
  j = validJson();
  j["parts"]["pelvic"]["texture"] = pngB64(seg::encodePng(Image(test::k_photoW + 1, test::k_photoH, 4)));
  expectDataErr(j.dump(), "parts.pelvic.texture is 25x16");
  j = validJson();
  j["parts"]["anal"]["base_labels"] = pngB64(seg::encodeScribble(LabelMap(4, 4)));
  expectDataErr(j.dump(), "parts.anal.base_labels is 4x4");
  j = validJson();
  j["parts"]["anal"]["texture"] = pngB64(seg::encodePng(Image(test::k_photoW, test::k_photoH, 3)));
  expectDataErr(j.dump(), "parts.anal.texture must be an RGBA image");
  j = validJson();
  j["parts"]["body"]["mask"] = 7;
  expectDataErr(j.dump(), "parts.body.mask must be a base64 PNG string or null");
  j = validJson();
  j["parts"]["body"]["mask"] = "";
  expectDataErr(j.dump(), "parts.body.mask is an empty image");
  j = validJson();
  auto mask = *base64Decode(j["parts"]["body"]["mask"].get<std::string>());
  mask.resize(mask.size() / 2);  // PNG cut off in its pixel data
  j["parts"]["body"]["mask"] = pngB64(mask);
  expectDataErr(j.dump(), "parts.body.mask");
}

TEST(ProjectFileMalformed, StrokeRadius) {
  json j = validJson();
  j["parts"]["body"]["strokes"][0]["radius"] = "nan";
  expectDataErr(j.dump(), "parts.body.strokes[0].radius must be a finite number > 0");
  j["parts"]["body"]["strokes"][0]["radius"] = nullptr;  // what nlohmann writes for a NaN double
  expectDataErr(j.dump(), "parts.body.strokes[0].radius");
  j["parts"]["body"]["strokes"][0]["radius"] = 0;
  expectDataErr(j.dump(), "parts.body.strokes[0].radius must be a finite number > 0, got 0");
  j["parts"]["body"]["strokes"][0]["radius"] = -2.5;
  expectDataErr(j.dump(), "radius must be a finite number > 0, got -2.5");
  j["parts"]["body"]["strokes"][0]["radius"] = 1e39;  // finite as a double, infinite as the float it is stored in
  expectDataErr(j.dump(), "radius must be a finite number > 0");
  j["parts"]["body"]["strokes"][0]["radius"] = 1e-50;  // positive as a double, 0 as a float
  expectDataErr(j.dump(), "radius must be a finite number > 0");
  // A number too large for a double: "1e999" in the text.
  j["parts"]["body"]["strokes"][0]["radius"] = 12345.5;
  std::string text = j.dump();
  std::size_t at = text.find("12345.5");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 7, "1e999");
  expectDataErr(text, "not valid JSON at parts.body.strokes[0].radius: number overflow");
  j["parts"]["body"]["strokes"][0].erase("radius");
  expectDataErr(j.dump(), "parts.body.strokes[0].radius is missing");
}

TEST(ProjectFileMalformed, StrokeFields) {
  json j = validJson();
  j["parts"]["dorsal"]["strokes"][1]["kind"] = "paint";
  expectDataErr(j.dump(), "parts.dorsal.strokes[1].kind must be \"foreground\", \"background\" or \"erase\"");
  j = validJson();
  j["parts"]["dorsal"]["strokes"][1]["kind"] = 1;
  expectDataErr(j.dump(), "parts.dorsal.strokes[1].kind must be a string");
  j = validJson();
  j["parts"]["dorsal"]["strokes"][2]["points"][1] = json::array({1.0, "nan"});
  expectDataErr(j.dump(), "parts.dorsal.strokes[2].points[1][1] must be a number");
  j = validJson();
  j["parts"]["dorsal"]["strokes"][2]["points"][1] = json::array({1.0});
  expectDataErr(j.dump(), "parts.dorsal.strokes[2].points[1] must be a point");
  j = validJson();
  j["parts"]["dorsal"]["strokes"][2]["points"][0] = json::array({-1e300, 0.0});
  expectDataErr(j.dump(), "parts.dorsal.strokes[2].points[0][0] must be a finite number");
  j = validJson();
  j["parts"]["dorsal"]["strokes"] = json::object();
  expectDataErr(j.dump(), "parts.dorsal.strokes must be an array");
  j = validJson();
  j["parts"]["dorsal"]["strokes"][0] = "stroke";
  expectDataErr(j.dump(), "parts.dorsal.strokes[0] must be an object");
  j = validJson();
  j["parts"]["dorsal"]["strokes"][0]["colour"] = "red";
  expectDataErr(j.dump(), "parts.dorsal.strokes[0] has unknown field \"colour\"");
}

TEST(ProjectFileMalformed, PartsAndContours) {
  json j = validJson();
  j["parts"]["tail"] = json::object();
  expectDataErr(j.dump(), "unknown part \"tail\"");
  j = validJson();
  j["parts"]["Body"] = json::object();  // names are case-sensitive
  expectDataErr(j.dump(), "unknown part \"Body\"");
  j = validJson();
  j["parts"]["body"]["mesh"] = nullptr;
  expectDataErr(j.dump(), "parts.body has unknown field \"mesh\"");
  j = validJson();
  j["parts"]["body"] = 3;
  expectDataErr(j.dump(), "parts.body must be an object");
  j = validJson();
  j["parts"]["caudal"]["contour"][0] = json::array({test::k_photoW, 0});
  expectDataErr(j.dump(), "parts.caudal.contour[0] [24,0] is outside the 24x16 photo");
  j["parts"]["caudal"]["contour"][0] = json::array({0, -1});
  expectDataErr(j.dump(), "outside the 24x16 photo");
  j["parts"]["caudal"]["contour"][0] = json::array({0, 18446744073709551615ull});
  expectDataErr(j.dump(), "outside the 24x16 photo");
  j["parts"]["caudal"]["contour"][0] = json::array({1.5, 2});
  expectDataErr(j.dump(), "parts.caudal.contour[0] must hold integer pixel coordinates");
  j["parts"]["caudal"]["contour"][0] = json::array({1, 2, 3});
  expectDataErr(j.dump(), "parts.caudal.contour[0] must be a pixel");
}

TEST(ProjectFileMalformed, Iterations) {
  json j = validJson();
  j["segmentation"]["iterations"] = -3;
  expectDataErr(j.dump(), "segmentation.iterations must be an integer in 1..100, got -3");
  j["segmentation"]["iterations"] = 0;
  expectDataErr(j.dump(), "segmentation.iterations must be an integer in 1..100, got 0");
  j["segmentation"]["iterations"] = 101;
  expectDataErr(j.dump(), "segmentation.iterations must be an integer in 1..100, got 101");
  j["segmentation"]["iterations"] = 5.5;
  expectDataErr(j.dump(), "segmentation.iterations must be an integer");
  j["segmentation"]["iterations"] = 18446744073709551615ull;
  expectDataErr(j.dump(), "segmentation.iterations must be an integer in 1..100");
  j["segmentation"].erase("iterations");
  expectDataErr(j.dump(), "segmentation.iterations is missing");
}

TEST(ProjectFileMalformed, MessagesStayOnOneLine) {
  json j = validJson();
  j["parts"]["fin\nwith newline"] = json::object();
  expectDataErr(j.dump(), "unknown part \"fin\\nwith newline\"");
  std::string longKey(100000, 'k');
  j = validJson();
  j["parts"][longKey] = json::object();
  try {
    parseProject(j.dump(), "case.fishproj");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_LT(std::string(e.what()).size(), 400u);
  }
}

// Random damage anywhere in a valid file: parsing either succeeds or throws fish::Error(DataErr), never anything
// else (no nlohmann exception, no crash).
TEST(ProjectFileMalformed, RandomDamageOnlyEverGivesDataErr) {
  const std::string text = serializeProject(makeFullProject());
  std::mt19937 rng(12345);
  int errors = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::string t = text;
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int k = 0; k < edits; ++k) {
      std::size_t at = rng() % t.size();
      switch (rng() % 3) {
        case 0:
          t[at] = static_cast<char>(rng());
          break;
        case 1:
          t.erase(at, 1 + rng() % 8);
          break;
        default:
          t.insert(at, 1, "0123456789\"[]{},:-.eE"[rng() % 21]);
      }
    }
    try {
      parseProject(t, "fuzz");
    } catch (const Error& e) {
      ++errors;
      EXPECT_EQ(e.code(), ExitCode::DataErr) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "trial " << trial << ": non-fish exception " << e.what();
    }
  }
  EXPECT_GT(errors, 300);  // most damage must be caught
}

// ---------------------------------------------------------------------------------------------------------------
// Files

TEST(ProjectFileLoad, MissingFileIsNoInput) {
  ScratchDir dir;
  try {
    loadProject(dir / "absent.fishproj");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::NoInput);
    EXPECT_NE(std::string(e.what()).find("absent.fishproj"), std::string::npos) << e.what();
  }
  try {
    loadProject(dir.path());
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::NoInput) << e.what();
  }
}

TEST(ProjectFileLoad, FileLargerThanTheLimitIsRefused) {
  ScratchDir dir;
  const auto path = dir / "huge.fishproj";
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::ftruncate(fd, static_cast<off_t>(kMaxProjectFileBytes) + 1), 0);  // sparse: costs no disk space
  ::close(fd);
  try {
    loadProject(path);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataErr);
    EXPECT_NE(std::string(e.what()).find("larger than the limit of 268435456 bytes"), std::string::npos) << e.what();
  }
}

// A long file is judged by its first 4 KiB where they decide (a syntax error inside them, a top level that is not
// an object): the message is the one the whole file would give. Where they do not decide, the whole file is read.
TEST(ProjectFileLoad, LongFilesAreJudgedByTheirFirstBytes) {
  ScratchDir dir;
  auto longFile = [&](const std::string& name, const std::string& head) {
    const auto path = dir / name;
    test::writeText(path, head);
    std::filesystem::resize_file(path, 64 << 20);  // zeros after the head: a hole
    return path;
  };
  auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::DataErr) << e.what();
      return std::string(e.what());
    }
    ADD_FAILURE() << "no error";
    return std::string();
  };
  const std::string bad = "{\"format\": fishmodel";
  const auto path = longFile("early.fishproj", bad);
  const std::string early = message([&] { loadProject(path); });
  EXPECT_EQ(early, message([&] { parseProject(bad + std::string(4096, ' ') + "}", path.string()); }));
  EXPECT_NE(early.find("not valid JSON at format"), std::string::npos) << early;
  const auto array = longFile("array.fishproj", "  [1, 2, 3]");
  EXPECT_EQ(message([&] { loadProject(array); }), array.string() + ": is not a project file (the top level is not a JSON object)");
  // A valid start: the zeros after it are the error, found in the whole file.
  const std::string start = serializeProject(makeFullProject()).substr(0, 100);
  const auto valid = longFile("valid_start.fishproj", start);
  EXPECT_NE(message([&] { loadProject(valid); }).find("not valid JSON"), std::string::npos);
  // A short file is parsed whole as before.
  test::writeText(dir / "short.fishproj", "  [1]");
  EXPECT_NE(message([&] { loadProject(dir / "short.fishproj"); }).find("the top level is not a JSON object"), std::string::npos);
}

// The memory budget: every image a project holds, at the photo's size, counted before any is decoded.
TEST(ProjectFileLimits, ImageBudgetIsCheckedOnTheDeclaredSizes) {
  // 7 parts x (labels 1 + mask 1 + texture 4) + photo 3 = 45 bytes per pixel: 5000 x 4800 is 1030 MiB.
  json j = validJson();
  j["photo"]["width"] = 5000;
  j["photo"]["height"] = 4800;
  expectDataErr(j.dump(), "its images take 1030 MiB decoded (a 5000x4800 photo and part images of 42 bytes per pixel), "
                          "more than the limit of 1024 MiB per project");
  // Fewer part images fit: without the textures it is 24 + 3 bytes per pixel; the next error is the real size.
  for (auto& [name, part] : j["parts"].items()) part.erase("texture");
  expectDataErr(j.dump(), "photo.png is 24x16, expected 5000x4800");
  // Nulls and missing parts count as nothing.
  j = validJson();
  j["photo"]["width"] = 7000;
  j["photo"]["height"] = 7000;
  for (const char* p : {"dorsal", "adipose", "caudal", "anal", "pelvic", "pectoral"}) j["parts"].erase(p);
  j["parts"]["body"]["texture"] = nullptr;
  expectDataErr(j.dump(), "photo.png is 24x16, expected 7000x7000");  // 3 + 2 bytes per pixel: 234 MiB
  checkProjectImageBudget(4800, 4800, 42, "fits");
  expectError([] { checkProjectImageBudget(5000, 4800, 42, "p"); }, ExitCode::DataErr, "p: its images take 1030 MiB");
}

TEST(ProjectFileLimits, SerializeRefusesProjectsOverTheBudget) {
  // Seven fully segmented parts of a 6000 x 5000 photo: 3 + 7 x 6 = 45 bytes per pixel, 1288 MiB. The budget is
  // checked before anything else, on the sizes alone, so the images here only claim their sizes.
  Project p;
  p.photo.width = 6000;
  p.photo.height = 5000;
  p.photo.channels = 3;
  p.photo.pixels = {0};
  for (Part part : kAllParts) {
    PartState& s = p.part(part);
    s.baseLabels.width = s.mask.width = 6000;
    s.baseLabels.height = s.mask.height = 5000;
    s.texture = p.photo;
    s.texture.channels = 4;
  }
  try {
    serializeProject(p);
    ADD_FAILURE() << "saved";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataErr) << e.what();
    EXPECT_EQ(std::string(e.what()),
              "cannot save project: its images take 1288 MiB decoded (a 6000x5000 photo and part images of 42 bytes "
              "per pixel), more than the limit of 1024 MiB per project");
  }
}

TEST(ProjectFileLoad, DamagedFileNamesThePath) {
  ScratchDir dir;
  const auto path = dir / "bad.fishproj";
  test::writeText(path, "{\"format\": ");
  try {
    loadProject(path);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataErr);
    EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": not valid JSON", 0), 0u) << e.what();
  }
}

TEST(ProjectFileLoad, SaveToUnwritablePlaceIsCantCreateAndKeepsNothing) {
  ScratchDir dir;
  test::writeText(dir / "file", "x");
  try {
    saveProject(makeFullProject(), dir / "file" / "p.fishproj");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::CantCreate) << e.what();
  }
  EXPECT_EQ(test::listDir(dir.path()), std::set<std::string>{"file"});
}

}  // namespace
}  // namespace fish::io
