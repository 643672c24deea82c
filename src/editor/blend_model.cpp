#include "editor/blend_model.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include "geom/error.h"
#include "io/model_file.h"

namespace fish::editor {

namespace fs = std::filesystem;

double clampWeight(double w) {
  if (std::isnan(w)) return 0.0;
  return std::clamp(w, 0.0, 1.0);
}

// --- ModelCatalog

void ModelCatalog::open(const fs::path& folder, bool create) {
  io::ModelDatabase db(folder, create);  // throws; the open database stays as it was
  m_db.emplace(std::move(db));
  m_canonical.clear();
  reload();
  ++m_revision;
}

const fs::path& ModelCatalog::folder() const {
  static const fs::path none;
  return m_db ? m_db->folder() : none;
}

io::ModelDatabase& ModelCatalog::db() {
  if (!m_db) throw Error(ExitCode::Usage, "no model database is open");
  return *m_db;
}

const io::ModelEntry* ModelCatalog::find(const std::string& name) const {
  for (const io::ModelEntry& e : m_entries)
    if (e.name == name) return &e;
  return nullptr;
}

void ModelCatalog::reload() {
  std::vector<io::ModelEntry> now = db().list();
  if (now == m_entries) return;
  m_entries = std::move(now);
  ++m_revision;
  std::set<std::string> hashes;
  for (const io::ModelEntry& e : m_entries) hashes.insert(e.sha256);
  std::erase_if(m_canonical, [&](const auto& kv) { return !hashes.contains(kv.first); });
}

void ModelCatalog::refresh() {
  if (m_db) reload();
}

const CanonicalModel& ModelCatalog::canonical(const io::ModelEntry& entry) {
  if (const auto it = m_canonical.find(entry.sha256); it != m_canonical.end()) return it->second;
  if (entry.broken) throw Error(ExitCode::DataErr, "model '" + entry.name + "': " + entry.error);
  CanonicalModel c = toCanonical(io::loadModel(entry.file));
  return m_canonical.emplace(entry.sha256, std::move(c)).first->second;
}

FishModel ModelCatalog::load(const io::ModelEntry& entry) {
  if (entry.broken) throw Error(ExitCode::DataErr, "model '" + entry.name + "': " + entry.error);
  return io::loadModel(entry.file);
}

std::string ModelCatalog::add(const FishModel& model, const std::string& name) {
  const std::string used = db().addModel(model, name);
  reload();
  return used;
}

void ModelCatalog::remove(const std::string& name) {
  db().remove(name);
  reload();
}

void ModelCatalog::rename(const std::string& from, const std::string& to) {
  db().rename(from, to);
  reload();
}

// --- BlendWeights

double BlendWeights::weight(const std::string& name) const {
  const auto it = weights.find(name);
  return it == weights.end() ? 0.0 : it->second;
}

void BlendWeights::choose(const std::string& name, bool on) {
  if (!on)
    weights.erase(name);
  else
    weights.try_emplace(name, 1.0);
}

void BlendWeights::set(const std::string& name, double w) { weights[name] = clampWeight(w); }

void BlendWeights::renamed(const std::string& from, const std::string& to) {
  const auto it = weights.find(from);
  if (it == weights.end() || from == to) return;
  const double w = it->second;
  weights.erase(it);
  weights[to] = w;
}

void BlendWeights::prune(const ModelCatalog& catalog) {
  std::erase_if(weights, [&](const auto& kv) {
    const io::ModelEntry* e = catalog.find(kv.first);
    return e == nullptr || e->broken;
  });
}

BlendInputs gatherBlend(ModelCatalog& catalog, const BlendWeights& weights) {
  BlendInputs in;
  for (const io::ModelEntry& e : catalog.entries()) {
    if (!weights.chosen(e.name)) continue;
    in.names.push_back(e.name);
    in.models.push_back(&catalog.canonical(e));
    in.weights.push_back(clampWeight(weights.weight(e.name)));
  }
  return in;
}

FishModel blendChosen(const BlendInputs& inputs, bool normalise) {
  if (inputs.models.empty()) throw Error(ExitCode::DataErr, "no model chosen: tick the models to blend");
  double sum = 0.0;
  for (double w : inputs.weights) sum += clampWeight(w);
  if (!(sum > 0.0)) throw Error(ExitCode::DataErr, "the weights sum to 0: raise a weight to blend");
  return fromCanonical(blend(inputs.models, inputs.weights, normalise));
}

// --- fit to photo

Mask fitTarget(const Project& project, glm::ivec2 size) {
  if (size.x < 1 || size.y < 1 || size.x > kMaxFitSide || size.y > kMaxFitSide)
    throw Error(ExitCode::Usage, "fit size must be 1.." + std::to_string(kMaxFitSide) + " pixels on each side");
  const PartState& body = project.part(Part::Body);
  if (!body.segmented()) throw Error(ExitCode::DataErr, "no body mask: segment the body first");
  auto check = [](const Mask& m, const char* when) {
    const std::size_t area = m.area();
    if (area == 0) throw Error(ExitCode::DataErr, std::string("the body mask is empty") + when);
    if (area == m.data.size())
      throw Error(ExitCode::DataErr, std::string("the body mask is all inside") + when + " (nothing to fit)");
  };
  check(body.mask, "");
  Mask target = resampleMask(body.mask, size.x, size.y);
  check(target, " at the fit size");
  return target;
}

Facing fitFacing(const std::optional<FishModel>& model, const ModelParams& params) {
  if (model) return model->axis.headRight ? Facing::Right : Facing::Left;
  if (params.headRight) return *params.headRight ? Facing::Right : Facing::Left;
  return Facing::Auto;
}

}  // namespace fish::editor
