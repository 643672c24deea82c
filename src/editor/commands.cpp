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

std::size_t approxBytes(const FishModel& m) {
  auto splineBytes = [](const ClosedBSpline& c) { return c.control.capacity() * sizeof(glm::dvec2); };
  std::size_t n = sizeof(FishModel) + splineBytes(m.bodyOutline) + bytesOf(m.bodyTexture);
  for (const BodySection& s : m.sections) n += sizeof(BodySection) + splineBytes(s.shape);
  for (const FinModel& f : m.fins) n += sizeof(FinModel) + splineBytes(f.outline) + bytesOf(f.texture);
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
    : m_other{std::move(project), std::move(filePath), std::nullopt, ModelParams{}, {}}, m_label(std::move(label)) {}

ReplaceProjectCommand::ReplaceProjectCommand(EditableState state, std::string label)
    : m_other(std::move(state)), m_label(std::move(label)) {}

void ReplaceProjectCommand::swapIn(EditableState& s) { std::swap(s, m_other); }
void ReplaceProjectCommand::apply(EditableState& s) { swapIn(s); }
void ReplaceProjectCommand::revert(EditableState& s) { swapIn(s); }

std::size_t ReplaceProjectCommand::byteSize() const {
  return sizeof(*this) + approxBytes(m_other.project) + (m_other.model ? approxBytes(*m_other.model) : 0) +
         m_label.capacity();
}

// --- ReplaceModelCommand

ReplaceModelCommand::ReplaceModelCommand(std::optional<FishModel> model, ModelParams params, std::string label)
    : m_model(std::move(model)), m_params(std::move(params)), m_label(std::move(label)) {}

void ReplaceModelCommand::swapIn(EditableState& s) {
  std::swap(s.model, m_model);
  std::swap(s.modelParams, m_params);
}

std::size_t ReplaceModelCommand::byteSize() const {
  return sizeof(*this) + (m_model ? approxBytes(*m_model) : 0) + m_label.capacity();
}

// --- SetSectionsCommand

SetSectionsCommand::SetSectionsCommand(int first, std::vector<BodySection> sections, std::vector<double> finDepths,
                                       std::string label)
    : m_first(first), m_sections(std::move(sections)), m_finDepths(std::move(finDepths)), m_label(std::move(label)) {}

void SetSectionsCommand::swapIn(EditableState& s) {
  if (!s.model || m_first < 0 || static_cast<std::size_t>(m_first) + m_sections.size() > s.model->sections.size() ||
      m_finDepths.size() != s.model->fins.size())
    throw Error(ExitCode::Software, "undo: section edit out of step with the model");
  for (std::size_t i = 0; i < m_sections.size(); ++i) std::swap(s.model->sections[m_first + i], m_sections[i]);
  for (std::size_t i = 0; i < m_finDepths.size(); ++i) std::swap(s.model->fins[i].depth, m_finDepths[i]);
}

std::size_t SetSectionsCommand::byteSize() const {
  std::size_t n = sizeof(*this) + m_label.capacity() + m_finDepths.capacity() * sizeof(double);
  for (const BodySection& b : m_sections) n += sizeof(BodySection) + b.shape.control.capacity() * sizeof(glm::dvec2);
  return n;
}

// --- SetFinSettingsCommand

SetFinSettingsCommand::SetFinSettingsCommand(int fin, FinSettings settings, std::string label)
    : m_fin(fin), m_settings(settings), m_label(std::move(label)) {}

void SetFinSettingsCommand::swapIn(EditableState& s) {
  if (!s.model || m_fin < 0 || m_fin >= static_cast<int>(s.model->fins.size()))
    throw Error(ExitCode::Software, "undo: fin edit out of step with the model");
  std::swap(s.model->fins[m_fin].settings, m_settings);
}

}  // namespace fish::editor
