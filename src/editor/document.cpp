#include "editor/document.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "geom/error.h"
#include "geom/model_builder.h"
#include "geom/section_edit.h"
#include "io/atomic_file.h"
#include "io/model_file.h"
#include "io/project_file.h"
#include "seg/eye_detect.h"
#include "seg/image_io.h"

namespace fish::editor {

Document::Document(std::size_t historyBudgetBytes) : m_historyBudget(historyBudgetBytes) {}
Document::Document(Document&&) = default;
Document& Document::operator=(Document&&) = default;
Document::~Document() = default;

// --- history

void Document::bump(const Changes& c) {
  ++m_revision;
  if (c.photo) ++m_photoRevision;
  if (c.masks) ++m_masksRevision;
  if (c.model) ++m_modelRevision;
  for (int i = 0; i < kPartCount; ++i)
    if (c.labelParts & (1u << i)) ++m_labelsRevision[i];
}

void Document::measure(Entry& e) {
  m_historyBytes -= e.bytes;
  e.bytes = e.command->byteSize();
  m_historyBytes += e.bytes;
}

void Document::enforceBudget() {
  while (m_historyBytes > m_historyBudget && m_undo.size() > 1) {
    m_historyBytes -= m_undo.front().bytes;
    m_baseId = m_undo.front().id;
    m_undo.pop_front();
  }
}

void Document::execute(std::unique_ptr<Command> command) {
  if (!command) return;
  command->apply(m_state);  // may throw; then nothing was pushed and the redo stack is intact
  for (Entry& e : m_redo) m_historyBytes -= e.bytes;
  m_redo.clear();
  const Changes changes = command->changes();
  m_undo.push_back(Entry{std::move(command), m_nextId++, 0});
  measure(m_undo.back());
  bump(changes);
  enforceBudget();
}

bool Document::undo() {
  if (m_undo.empty()) return false;
  Entry e = std::move(m_undo.back());
  m_undo.pop_back();
  e.command->revert(m_state);
  measure(e);
  bump(e.command->changes());
  m_redo.push_back(std::move(e));
  return true;
}

bool Document::redo() {
  if (m_redo.empty()) return false;
  Entry e = std::move(m_redo.back());
  m_redo.pop_back();
  e.command->apply(m_state);
  measure(e);
  bump(e.command->changes());
  m_undo.push_back(std::move(e));
  enforceBudget();
  return true;
}

std::string Document::undoLabel() const { return m_undo.empty() ? std::string() : m_undo.back().command->label(); }
std::string Document::redoLabel() const { return m_redo.empty() ? std::string() : m_redo.back().command->label(); }

// --- edits

bool Document::addStroke(Part p, Stroke stroke) {
  if (!hasPhoto() || !(stroke.radius > 0.0f) || !std::isfinite(stroke.radius)) return false;
  std::erase_if(stroke.points, [](glm::vec2 q) { return !std::isfinite(q.x) || !std::isfinite(q.y); });
  if (stroke.points.empty()) return false;
  execute(std::make_unique<AddStrokeCommand>(p, std::move(stroke)));
  return true;
}

bool Document::clearMarks(Part p) {
  if (!project().part(p).hasMarks()) return false;
  execute(std::make_unique<SetMarksCommand>(p, LabelMap{}, std::vector<Stroke>{}, "Clear marks"));
  return true;
}

void Document::importScribbleFile(Part p, const std::filesystem::path& path) {
  if (!hasPhoto()) throw Error(ExitCode::Usage, "import scribble: open a photo first");
  const Image& photo = project().photo;
  LabelMap labels = seg::loadScribble(path, photo.width, photo.height);  // throws on any problem
  execute(std::make_unique<SetMarksCommand>(p, std::move(labels), std::vector<Stroke>{}, "Import scribble"));
}

void Document::exportScribbleFile(Part p, const std::filesystem::path& path) const {
  if (!hasPhoto()) throw Error(ExitCode::Usage, "export scribble: open a photo first");
  const std::vector<std::uint8_t> png = seg::encodeScribble(project().labels(p));
  io::writeFileAtomic(path, png);
}

void Document::setSegmentation(std::vector<SegmentationResult> results, std::string label) {
  const Image& photo = project().photo;
  for (const SegmentationResult& r : results) {
    const bool empty = r.mask.empty() && r.texture.empty() && r.contour.empty();
    const bool sized = r.mask.width == photo.width && r.mask.height == photo.height &&
                       r.mask.data.size() == static_cast<std::size_t>(photo.width) * photo.height &&
                       r.texture.width == photo.width && r.texture.height == photo.height &&
                       r.texture.channels == 4;
    if (!empty && !sized)
      throw Error(ExitCode::Software, "segmentation result for " + std::string(partName(r.part)) +
                                          " does not match the photo size");
  }
  if (results.empty()) return;
  execute(std::make_unique<SetSegmentationCommand>(std::move(results), std::move(label)));
}

bool Document::setIterations(int iterations) {
  iterations = std::clamp(iterations, 1, 100);
  if (iterations == project().segmentation.iterations) return false;
  execute(std::make_unique<SetIterationsCommand>(iterations));
  return true;
}

void Document::openPhotoFile(const std::filesystem::path& path) {
  Project p;
  p.photo = seg::loadPhoto(path);  // throws NoInput / DataErr; nothing changed yet
  p.photoPath = path.string();
  execute(std::make_unique<ReplaceProjectCommand>(std::move(p), std::filesystem::path{}, "Open photo"));
  // A freshly opened photo has nothing worth saving yet.
  m_savedId = currentId();
}

void Document::openProjectFile(const std::filesystem::path& path) {
  Project p = io::loadProject(path);  // throws; nothing changed yet
  execute(std::make_unique<ReplaceProjectCommand>(std::move(p), path, "Open project"));
  m_savedId = currentId();
}

void Document::openFile(const std::filesystem::path& path) {
  if (path.extension() == ".fishproj")
    openProjectFile(path);
  else if (path.extension() == ".glb")
    openModelFile(path);
  else
    openPhotoFile(path);
}

void Document::saveProjectFile(const std::filesystem::path& path) {
  if (!hasPhoto()) throw Error(ExitCode::Usage, "save: there is no photo to save");
  io::saveProject(project(), path);  // throws; the document is unchanged then
  m_state.filePath = path;
  m_savedId = currentId();
}

// --- model stage

void Document::buildModel() {
  FishModel m = fish::buildModel(project(), modelParams());  // throws; nothing changed yet
  if (m.params.eyes) m.eye = seg::detectEye(m);
  execute(std::make_unique<ReplaceModelCommand>(std::move(m), modelParams(), "Build 3D model"));
}

bool Document::setModelParams(const ModelParams& params, std::string label) {
  checkParams(params);
  if (params == modelParams()) return false;
  std::optional<FishModel> m = model();
  if (m) {
    const ModelParams& old = m->params;
    if (params.bodySplinePoints != old.bodySplinePoints || params.finSplinePoints != old.finSplinePoints ||
        params.finKindSplinePoints != old.finKindSplinePoints) {
      // The outlines are refitted from the contours, which only the project has.
      const std::vector<FinModel> oldFins = m->fins;
      const std::optional<EyeModel> oldEye = m->eye;
      m = fish::buildModel(project(), params);
      m->eye = oldEye;
      for (FinModel& f : m->fins)
        for (const FinModel& o : oldFins)
          if (o.kind == f.kind) f.settings = o.settings;
    } else {
      ModelParams sectionsPart = params, oldSectionsPart = old;
      sectionsPart.depthScale = oldSectionsPart.depthScale = 1.0;
      sectionsPart.eyes = oldSectionsPart.eyes = true;  // showing the eyes or not changes no section
      sectionsPart.lengthMetres = oldSectionsPart.lengthMetres = kDefaultLengthMetres;  // the export's scale only
      m->params = params;
      if (sectionsPart != oldSectionsPart) rebuildSections(*m);  // the depth scale alone is applied when lofting
    }
    // Eyes switched on for a model that has none yet (built without them, or opened): look for one now.
    if (params.eyes && !old.eyes && !m->eye) m->eye = seg::detectEye(*m);
  }
  execute(std::make_unique<ReplaceModelCommand>(std::move(m), params, std::move(label)));
  return true;
}

bool Document::moveSectionPoint(int section, int point, glm::dvec2 uv, bool symmetric, int falloffSections) {
  if (!hasModel()) throw Error(ExitCode::Usage, "move section point: build or open a model first");
  // Only the sections and fins change; copy those into a scratch model (not the textures).
  FishModel edited;
  edited.photoWidth = model()->photoWidth;
  edited.photoHeight = model()->photoHeight;
  edited.params = model()->params;
  edited.bodyOutline = model()->bodyOutline;
  edited.axis = model()->axis;
  edited.sections = model()->sections;
  edited.fins.reserve(model()->fins.size());
  for (const FinModel& f : model()->fins) {
    FinModel c = f;
    c.texture = Image{};
    edited.fins.push_back(std::move(c));
  }
  moveSectionControlPoint(edited, section, point, uv, symmetric, falloffSections);  // throws Usage
  return commitSectionEdit(edited, "Move section point");
}

bool Document::commitSectionEdit(const FishModel& edited, std::string label) {
  if (!hasModel()) throw Error(ExitCode::Usage, "section edit: there is no model");
  const FishModel& cur = *model();
  if (edited.sections.size() != cur.sections.size() || edited.fins.size() != cur.fins.size())
    throw Error(ExitCode::Software, "section edit: the edited model does not match the document's");
  int first = -1, last = -1;
  for (std::size_t k = 0; k < cur.sections.size(); ++k) {
    if (edited.sections[k].shape.size() != cur.sections[k].shape.size())
      throw Error(ExitCode::Software, "section edit: control point counts differ");
    if (edited.sections[k] != cur.sections[k]) {
      if (first < 0) first = static_cast<int>(k);
      last = static_cast<int>(k);
    }
  }
  std::vector<double> depths;
  bool depthsChanged = false;
  for (std::size_t i = 0; i < cur.fins.size(); ++i) {
    depths.push_back(edited.fins[i].depth);
    depthsChanged = depthsChanged || edited.fins[i].depth != cur.fins[i].depth;
  }
  if (first < 0 && !depthsChanged) return false;
  std::vector<BodySection> sections;
  if (first >= 0) sections.assign(edited.sections.begin() + first, edited.sections.begin() + last + 1);
  execute(std::make_unique<SetSectionsCommand>(std::max(first, 0), std::move(sections), std::move(depths),
                                               std::move(label)));
  return true;
}

bool Document::setFinSettings(int fin, const FinSettings& settings, std::string label) {
  if (!hasModel() || fin < 0 || fin >= static_cast<int>(model()->fins.size()))
    throw Error(ExitCode::Usage, "fin settings: no such fin");
  checkFinSettings(settings);  // Usage: not finite, or a thickness out of range
  if (model()->fins[fin].settings == settings) return false;
  execute(std::make_unique<SetFinSettingsCommand>(fin, settings, std::move(label)));
  return true;
}

namespace {

// The photo a model without a project shows on the canvas: its textures (body first, fins over it by alpha) over
// a grey background; photo size, RGB.
Image photoFromModel(const FishModel& m) {
  Image photo(m.photoWidth, m.photoHeight, 3, 96);
  auto over = [&](const Image& t) {
    if (t.empty() || t.width != photo.width || t.height != photo.height || t.channels != 4) return;
    for (int y = 0; y < photo.height; ++y)
      for (int x = 0; x < photo.width; ++x) {
        const std::uint8_t* s = t.at(x, y);
        std::uint8_t* d = photo.at(x, y);
        for (int c = 0; c < 3; ++c) d[c] = static_cast<std::uint8_t>((s[c] * s[3] + d[c] * (255 - s[3]) + 127) / 255);
      }
  };
  over(m.bodyTexture);
  for (const FinModel& f : m.fins) over(f.texture);
  return photo;
}

}  // namespace

void Document::openModelFile(const std::filesystem::path& path) {
  FishModel m = io::loadModel(path);  // throws NoInput / DataErr; nothing changed yet
  EditableState s;
  s.project.photo = photoFromModel(m);
  s.modelParams = m.params;
  s.model = std::move(m);
  s.modelPath = path;
  execute(std::make_unique<ReplaceProjectCommand>(std::move(s), "Open model"));
  m_savedId = currentId();
  m_modelSavedRevision = m_modelRevision;
}

void Document::setModel(FishModel model, std::string label) {
  checkModel(model);  // throws; nothing changed yet
  ModelParams params = model.params;
  execute(std::make_unique<ReplaceModelCommand>(std::move(model), params, std::move(label)));
}

void Document::saveModelFile(const std::filesystem::path& path) {
  if (!hasModel()) throw Error(ExitCode::Usage, "save model: build or open a model first");
  io::saveModel(*model(), path);  // atomic; throws and leaves the document unchanged
  m_state.modelPath = path;
  m_modelSavedRevision = m_modelRevision;
}

std::string Document::displayName() const {
  if (!filePath().empty()) return filePath().filename().string();
  if (!project().photoPath.empty()) return std::filesystem::path(project().photoPath).filename().string();
  if (!modelPath().empty()) return modelPath().filename().string();
  return "untitled";
}

}  // namespace fish::editor
