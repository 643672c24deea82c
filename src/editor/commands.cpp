#include "editor/commands.h"

#include <stdexcept>
#include <utility>

#include "geom/error.h"

namespace fish::editor {

namespace {

std::size_t bytesOf(const LabelMap& l) { return l.data.capacity(); }
std::size_t bytesOf(const Mask& m) { return m.data.capacity(); }
std::size_t bytesOf(const Image& i) { return i.pixels.capacity(); }
std::size_t bytesOf(const Contour& c) { return c.capacity() * sizeof(glm::ivec2); }
std::size_t bytesOf(const Stroke& s) { return sizeof(Stroke) + s.points.capacity() * sizeof(glm::vec2); }
std::size_t bytesOf(const std::vector<Stroke>& v) {
  std::size_t n = 0;
  for (const Stroke& s : v) n += bytesOf(s);
  return n;
}

std::string partLabel(std::string_view what, Part p) {
  std::string s(what);
  s += " (";
  s += partName(p);
  s += ")";
  return s;
}

}  // namespace

std::size_t approxBytes(const PartState& s) {
  return sizeof(PartState) + bytesOf(s.baseLabels) + bytesOf(s.strokes) + bytesOf(s.mask) + bytesOf(s.contour) +
         bytesOf(s.texture);
}

std::size_t approxBytes(const Project& p) {
  std::size_t n = sizeof(Project) + p.photoPath.capacity() + bytesOf(p.photo);
  for (const PartState& s : p.parts) n += approxBytes(s);
  return n;
}

// --- AddStrokeCommand

AddStrokeCommand::AddStrokeCommand(Part part, Stroke stroke) : m_part(part), m_stroke(std::move(stroke)) {}

void AddStrokeCommand::apply(EditableState& s) { s.project.part(m_part).strokes.push_back(m_stroke); }

void AddStrokeCommand::revert(EditableState& s) {
  auto& strokes = s.project.part(m_part).strokes;
  // The history is linear, so the stroke this command added is the last one when it is reverted.
  if (strokes.empty() || strokes.back() != m_stroke)
    throw Error(ExitCode::Software, "undo: stroke history out of step with the document");
  strokes.pop_back();
}

std::string AddStrokeCommand::label() const {
  const char* kind = m_stroke.kind == StrokeKind::Foreground   ? "Foreground stroke"
                     : m_stroke.kind == StrokeKind::Background ? "Background stroke"
                                                               : "Erase stroke";
  return partLabel(kind, m_part);
}

std::size_t AddStrokeCommand::byteSize() const { return sizeof(*this) + bytesOf(m_stroke); }

// --- SetMarksCommand

SetMarksCommand::SetMarksCommand(Part part, LabelMap base, std::vector<Stroke> strokes, std::string label)
    : m_part(part), m_base(std::move(base)), m_strokes(std::move(strokes)), m_label(partLabel(label, part)) {}

void SetMarksCommand::swapIn(EditableState& s) {
  PartState& ps = s.project.part(m_part);
  std::swap(ps.baseLabels, m_base);
  std::swap(ps.strokes, m_strokes);
}
void SetMarksCommand::apply(EditableState& s) { swapIn(s); }
void SetMarksCommand::revert(EditableState& s) { swapIn(s); }

std::size_t SetMarksCommand::byteSize() const {
  return sizeof(*this) + bytesOf(m_base) + bytesOf(m_strokes) + m_label.capacity();
}

// --- SetSegmentationCommand

SetSegmentationCommand::SetSegmentationCommand(std::vector<SegmentationResult> results, std::string label)
    : m_results(std::move(results)), m_label(std::move(label)) {}

void SetSegmentationCommand::swapIn(EditableState& s) {
  for (SegmentationResult& r : m_results) {
    PartState& ps = s.project.part(r.part);
    std::swap(ps.mask, r.mask);
    std::swap(ps.contour, r.contour);
    std::swap(ps.texture, r.texture);
  }
}
void SetSegmentationCommand::apply(EditableState& s) { swapIn(s); }
// Reverting restores the parts in reverse order, which matters only if a part appears twice (it then ends with
// the value it had before the first).
void SetSegmentationCommand::revert(EditableState& s) {
  for (auto it = m_results.rbegin(); it != m_results.rend(); ++it) {
    PartState& ps = s.project.part(it->part);
    std::swap(ps.mask, it->mask);
    std::swap(ps.contour, it->contour);
    std::swap(ps.texture, it->texture);
  }
}

std::size_t SetSegmentationCommand::byteSize() const {
  std::size_t n = sizeof(*this) + m_label.capacity();
  for (const SegmentationResult& r : m_results)
    n += sizeof(r) + bytesOf(r.mask) + bytesOf(r.contour) + bytesOf(r.texture);
  return n;
}

// --- SetIterationsCommand

SetIterationsCommand::SetIterationsCommand(int iterations) : m_value(iterations) {}
void SetIterationsCommand::apply(EditableState& s) { std::swap(s.project.segmentation.iterations, m_value); }
void SetIterationsCommand::revert(EditableState& s) { std::swap(s.project.segmentation.iterations, m_value); }

// --- ReplaceProjectCommand

ReplaceProjectCommand::ReplaceProjectCommand(Project project, std::filesystem::path filePath, std::string label)
    : m_other{std::move(project), std::move(filePath)}, m_label(std::move(label)) {}

void ReplaceProjectCommand::swapIn(EditableState& s) {
  std::swap(s.project, m_other.project);
  std::swap(s.filePath, m_other.filePath);
}
void ReplaceProjectCommand::apply(EditableState& s) { swapIn(s); }
void ReplaceProjectCommand::revert(EditableState& s) { swapIn(s); }

std::size_t ReplaceProjectCommand::byteSize() const {
  return sizeof(*this) + approxBytes(m_other.project) + m_label.capacity();
}

}  // namespace fish::editor
