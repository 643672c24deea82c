// Fins re-attached on blended bodies (issue 9, item 5): every fin root of the 2- and 3-model blends of the shared
// fish lies on the blended body's surface, within 0.5 % of the body length (the gap of fin_gap.h: 3D distance from
// the fin model's placed root to the body mesh; finMeshes then moves the mesh's root the rest of the way), the
// caudal fin within 0.75 %: its root crosses the tail's end, where the body mesh closes over kBodyCapRings rings
// that re-attachment's canonical profile only approximates (built models' own caudal roots are 0.8-2.4 % off). Flank fins (a pectoral fin across the flank) are flat fins at one
// depth on a curved surface: they must lie within the body's side view, and in depth be off the surface by no more
// than the least any one depth achieves under their root (half the surface's depth range there) + 0.5 % L.
//
// Models: each shared fish segmented from its scribbles with GrabCut and built by fish::buildModel, as
// `fishmodel build PHOTO --part NAME=scribble_NAME.png ...` does (body first, then the fins in kAllParts order),
// once per test process.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "fin_gap.h"
#include "geom/blend.h"
#include "geom/model_builder.h"
#include "seg/grabcut.h"
#include "seg/image_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace fish {
namespace {

constexpr double kMaxGap = 0.005;  // of the body length
constexpr double kMaxCaudalGap = 0.0075;
// A fin re-attached on another body is warped (its texture through mean value coordinates of its outline): the
// share of its outline's pixels with an opaque texture may drop by this much from that on its own body (one-hot).
constexpr double kOpaqueLoss = 0.05;

struct SharedFish {
  std::string name;
  FishModel model;
  CanonicalModel canonical;
  std::map<Part, bool> flank;      // per fin kind: a flank fin (fin_gap.h's test on its own body)
  std::map<Part, double> opaque;   // per fin kind: opaqueShare of the fin as the blend represents it (one-hot)
};

// Share of a fin polygon's pixels where the fin texture is opaque (alpha >= 128): the texture follows the outline.
double opaqueShare(const FishModel& m, const FinModel& fin) {
  std::vector<glm::dvec2> raster = finPolygon(fin);
  for (glm::dvec2& q : raster) q += glm::dvec2(0.5);  // photo -> raster frame
  const Mask inside = rasterizePolygon(raster, m.photoWidth, m.photoHeight);
  std::size_t n = 0, opaque = 0;
  for (int y = 0; y < inside.height; ++y)
    for (int x = 0; x < inside.width; ++x)
      if (inside.at(x, y)) {
        ++n;
        opaque += fin.texture.at(x, y)[3] >= 128;
      }
  return n ? static_cast<double>(opaque) / n : 0.0;
}

// The shared fish built from their scribbles, once per process.
const std::vector<SharedFish>& sharedFish() {
  static const std::vector<SharedFish> fish = [] {
    std::vector<SharedFish> out;
    for (const std::string& name : test::sharedFishNames("scribble_body.png")) {
      const fs::path dir = fs::path(FISH_DATA_DIR) / name;
      Project p;
      p.photo = seg::loadPhoto(dir / "photo.png");
      std::vector<Part> order;
      for (Part part : kAllParts) {  // body first, then the fins in kAllParts order (the CLI tests' order)
        const fs::path s = dir / ("scribble_" + std::string(partName(part)) + ".png");
        if (!fs::exists(s)) continue;
        p.part(part).baseLabels = seg::loadScribble(s, p.photo.width, p.photo.height);
        order.push_back(part);
      }
      for (Part part : order) seg::segmentProjectPart(p, part, seg::GrabCutOptions{});
      SharedFish f{name, buildModel(p, ModelParams{}), {}, {}, {}};
      f.canonical = toCanonical(f.model);
      const std::vector<test::FinGap> gaps = test::finRootGaps(f.model);
      const FishModel own = fromCanonical(f.canonical);  // its 64x64 fin textures
      for (std::size_t i = 0; i < gaps.size(); ++i) {
        f.flank[gaps[i].kind] = gaps[i].flank;
        f.opaque[gaps[i].kind] = opaqueShare(own, own.fins[i]);
      }
      out.push_back(std::move(f));
    }
    return out;
  }();
  return fish;
}

const SharedFish* fishNamed(const std::string& name) {
  for (const SharedFish& f : sharedFish())
    if (f.name == name) return &f;
  return nullptr;
}

struct BlendResult {
  double worstGap = 0.0;        // over the fins measured by the plain gap
  std::string worstFin;
  double worstDepthExcess = 0.0;  // flank fins: depthMiss - bestDepthMiss
  double worstFlankDepth = 0.0;   // flank fins: depthMiss
  double leastOpaque = 1.0;       // of the fins only one picked model has
  double worstOpaqueLoss = 0.0;   // their opaque share on their own body less that on the blend
};

// Blends the picked fish with weights w and checks every fin of the result (see the top of this file). A fin's kind
// is a flank fin when the picked models that have it are, by weight, mostly flank fins. A fin only one picked model
// has is that model's fin moved onto the blended body: its texture must have moved with it (as opaque inside its
// outline as that fin on its own body, in the blend's 64x64 fin texture, less kOpaqueLoss).
BlendResult checkBlend(const std::vector<const SharedFish*>& pick, const std::vector<double>& w) {
  std::vector<const CanonicalModel*> ptrs;
  std::string label;
  for (const SharedFish* f : pick) {
    ptrs.push_back(&f->canonical);
    label += (label.empty() ? "" : " + ") + f->name;
  }
  const FishModel m = fromCanonical(blend(ptrs, w));
  BlendResult r;
  const std::vector<test::FinGap> gaps = test::finRootGaps(m);
  EXPECT_EQ(gaps.size(), m.fins.size()) << label;
  for (std::size_t i = 0; i < gaps.size(); ++i) {
    const test::FinGap& g = gaps[i];
    const std::string fin = std::string(partName(g.kind));
    double has = 0.0, flank = 0.0;
    std::vector<const SharedFish*> owners;
    for (std::size_t k = 0; k < pick.size(); ++k)
      if (pick[k]->flank.count(g.kind)) {
        has += w[k];
        flank += pick[k]->flank.at(g.kind) ? w[k] : 0.0;
        owners.push_back(pick[k]);
      }
    if (flank >= 0.5 * has) {
      EXPECT_TRUE(g.onFlank) << label << ": " << fin << " root leaves the body's side view";
      EXPECT_LE(g.depthMiss, g.bestDepthMiss + kMaxGap) << label << ": " << fin;
      r.worstDepthExcess = std::max(r.worstDepthExcess, g.depthMiss - g.bestDepthMiss);
      r.worstFlankDepth = std::max(r.worstFlankDepth, g.depthMiss);
    } else {
      EXPECT_LE(g.gap, g.kind == Part::Caudal ? kMaxCaudalGap : kMaxGap)
          << label << ": " << fin << " (plane " << g.planeGap << ", depth " << g.depthGap
                                << ")";
      if (g.gap >= r.worstGap) {
        r.worstGap = g.gap;
        r.worstFin = fin;
      }
    }
    if (owners.size() == 1 && !m.fins[i].texture.empty()) {
      const double opaque = opaqueShare(m, m.fins[i]);
      EXPECT_GE(opaque, owners[0]->opaque.at(g.kind) - kOpaqueLoss) << label << ": " << fin;
      r.leastOpaque = std::min(r.leastOpaque, opaque);
      r.worstOpaqueLoss = std::max(r.worstOpaqueLoss, owners[0]->opaque.at(g.kind) - opaque);
    }
  }
  char wbuf[64] = "";
  for (const double x : w) std::snprintf(wbuf + std::strlen(wbuf), sizeof wbuf - std::strlen(wbuf), " %.2f", x);
  std::printf("%-58s w%-16s max gap %.4f L (%s)  flank depth %.4f L (excess %.4f)  moved fins opaque >= %.3f\n",
              label.c_str(), wbuf, r.worstGap, r.worstFin.c_str(), r.worstFlankDepth, r.worstDepthExcess,
              r.leastOpaque);
  return r;
}

TEST(FinAttach, BuiltFinsAsTheBuilderLeftThem) {
  const std::vector<SharedFish>& all = sharedFish();
  if (all.size() < 3) GTEST_SKIP() << "no shared data";
  // For reference (not asserted: the builder's own attachment is not what this issue changes): the builder's base
  // band is 3 px wide and a paired fin's depth is inset, so a built fin's root is a few px off its own body.
  for (const SharedFish& f : all)
    for (const test::FinGap& g : test::finRootGaps(f.model))
      std::printf("%-20s %-9s gap %.4f L (plane %.4f, depth %.4f)%s  opaque %.3f\n", f.name.c_str(),
                  std::string(partName(g.kind)).c_str(), g.gap, g.planeGap, g.depthGap,
                  g.flank ? " flank" : "", f.opaque.at(g.kind));
}

TEST(FinAttach, TwoAndThreeModelBlendsOfTheSharedFish) {
  const std::vector<SharedFish>& all = sharedFish();
  if (all.size() < 3) GTEST_SKIP() << "no shared data";
  const std::size_t n = all.size();
  double worst = 0.0, worstExcess = 0.0, worstLoss = 0.0;
  int blends = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (const std::vector<double>& w : {std::vector<double>{0.5, 0.5}, std::vector<double>{0.8, 0.2},
                                           std::vector<double>{0.2, 0.8}}) {
        const BlendResult r = checkBlend({&all[i], &all[j]}, w);
        worst = std::max(worst, r.worstGap);
        worstExcess = std::max(worstExcess, r.worstDepthExcess);
        worstLoss = std::max(worstLoss, r.worstOpaqueLoss);
        ++blends;
      }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k)
        for (const std::vector<double>& w :
             {std::vector<double>{1.0, 1.0, 1.0}, std::vector<double>{0.6, 0.3, 0.1}}) {
          const BlendResult r = checkBlend({&all[i], &all[j], &all[k]}, w);
          worst = std::max(worst, r.worstGap);
          worstExcess = std::max(worstExcess, r.worstDepthExcess);
          worstLoss = std::max(worstLoss, r.worstOpaqueLoss);
          ++blends;
        }
  std::printf("%d blends: worst gap %.4f L, worst flank depth excess %.4f L (limit %.3f L), worst opaque loss of a "
              "moved fin %.3f (limit %.2f)\n",
              blends, worst, worstExcess, kMaxGap, worstLoss, kOpaqueLoss);
}

// What blends did before fins were re-attached: a fin only one model has was that model's fin unchanged on the
// blended body. The gap measure sees it (the 50/50 clownfish + moonwrasse of issue 9: dorsal, anal and pelvic fins
// detached), and blend() now puts the same fins on the body.
TEST(FinAttach, ClownfishMoonwrasseHalfwayFinsWereDetached) {
  const SharedFish* clown = fishNamed("clownfish");
  const SharedFish* wrasse = fishNamed("moonwrasse");
  if (!clown || !wrasse) GTEST_SKIP() << "no shared data";
  CanonicalModel b = blend({&clown->canonical, &wrasse->canonical}, {0.5, 0.5});
  CanonicalModel old = b;
  for (std::size_t s = 0; s < kCanonFinKinds.size(); ++s)
    if (kCanonFinKinds[s] != Part::Caudal && b.fins[s].present) old.fins[s] = clown->canonical.fins[s];
  const std::vector<test::FinGap> before = test::finRootGaps(fromCanonical(old));
  const std::vector<test::FinGap> after = test::finRootGaps(fromCanonical(b));
  ASSERT_EQ(before.size(), after.size());
  int detached = 0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    std::printf("%-9s gap without re-attaching %.4f L, re-attached %.4f L\n",
                std::string(partName(before[i].kind)).c_str(), before[i].gap, after[i].gap);
    if (before[i].kind == Part::Caudal) continue;
    EXPECT_GT(before[i].gap, 4.0 * kMaxGap) << partName(before[i].kind);
    EXPECT_LE(after[i].gap, kMaxGap) << partName(after[i].kind);
    ++detached;
  }
  EXPECT_EQ(detached, 3);  // dorsal, anal, pelvic
}

// A one-hot blend is not re-attached: it returns the model bit for bit (its fins are on their own body).
TEST(FinAttach, OneHotBlendIsTheModel) {
  const std::vector<SharedFish>& all = sharedFish();
  if (all.size() < 3) GTEST_SKIP() << "no shared data";
  for (std::size_t i = 0; i + 1 < all.size(); ++i) {
    EXPECT_EQ(blend({&all[i].canonical, &all[i + 1].canonical}, {1.0, 0.0}), all[i].canonical) << all[i].name;
    EXPECT_EQ(blend({&all[i].canonical, &all[i + 1].canonical}, {0.0, 2.0}, false).fins, all[i + 1].canonical.fins);
  }
}

}  // namespace
}  // namespace fish
