#include "editor/document.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "geom/error.h"
#include "io/atomic_file.h"
#include "io/project_file.h"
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
  else
    openPhotoFile(path);
}

void Document::saveProjectFile(const std::filesystem::path& path) {
  if (!hasPhoto()) throw Error(ExitCode::Usage, "save: there is no photo to save");
  io::saveProject(project(), path);  // throws; the document is unchanged then
  m_state.filePath = path;
  m_savedId = currentId();
}

std::string Document::displayName() const {
  if (!filePath().empty()) return filePath().filename().string();
  if (!project().photoPath.empty()) return std::filesystem::path(project().photoPath).filename().string();
  return "untitled";
}

}  // namespace fish::editor
