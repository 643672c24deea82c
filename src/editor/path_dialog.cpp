#include "editor/path_dialog.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdlib>
#include <string_view>
#include <system_error>

#include <imgui.h>
#include <imgui_stdlib.h>

namespace fish::editor {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxEntries = 2000;  // a listing, not a file manager: huge folders are cut short
constexpr std::array<std::string_view, 8> kPhotoExtensions = {".png", ".jpg",  ".jpeg", ".bmp",
                                                             ".tif", ".tiff", ".webp", ".fishproj"};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// "~" and "~/..." expand to $HOME, as a shell would.
fs::path expandHome(const std::string& text) {
  if (!text.empty() && text[0] == '~' && (text.size() == 1 || text[1] == '/')) {
    if (const char* home = std::getenv("HOME"))
      return fs::path(home) / text.substr(std::min<std::size_t>(2, text.size()));
  }
  return fs::path(text);
}

// The folder a typed path refers to: itself when it is one (or ends with '/'), else its parent.
fs::path folderOf(const std::string& text) {
  if (text.empty()) {
    std::error_code ec;
    return fs::current_path(ec);
  }
  const fs::path p = expandHome(text);
  std::error_code ec;
  if (text.back() == '/' || fs::is_directory(p, ec)) return p;
  fs::path parent = p.parent_path();
  if (parent.empty()) parent = fs::current_path(ec);
  return parent;
}

}  // namespace

const char* PathDialog::title(Purpose p) {
  switch (p) {
    case Purpose::OpenPhoto: return "Open photo";
    case Purpose::OpenProject: return "Open project";
    case Purpose::SaveProject: return "Save project as";
    case Purpose::ImportScribble: return "Import scribble";
    case Purpose::ExportScribble: return "Export scribble";
    case Purpose::OpenModel: return "Open model";
    case Purpose::SaveModel: return "Save model as";
  }
  return "Path";
}

void PathDialog::open(Purpose purpose, const fs::path& initial) {
  m_purpose = purpose;
  m_text = initial.string();
  m_openRequested = true;
  m_listedDir.clear();
}

bool PathDialog::matchesFilter(const fs::path& p) const {
  const std::string ext = lower(p.extension().string());
  switch (m_purpose) {
    case Purpose::OpenPhoto:
      return std::find(kPhotoExtensions.begin(), kPhotoExtensions.end(), ext) != kPhotoExtensions.end();
    case Purpose::OpenProject:
    case Purpose::SaveProject: return ext == ".fishproj";
    case Purpose::ImportScribble:
    case Purpose::ExportScribble: return ext == ".png";
    case Purpose::OpenModel:
    case Purpose::SaveModel: return ext == ".glb";
  }
  return true;
}

void PathDialog::refreshListing() {
  const fs::path dir = folderOf(m_text);
  m_listedDir = dir;
  m_entries.clear();
  m_listingError.clear();
  std::error_code ec;
  fs::directory_iterator it(dir.empty() ? fs::path(".") : dir, fs::directory_options::skip_permission_denied, ec);
  if (ec) {
    m_listingError = "cannot list " + dir.string() + ": " + ec.message();
    return;
  }
  for (; it != fs::directory_iterator() && m_entries.size() < kMaxEntries; it.increment(ec)) {
    if (ec) break;
    const std::string name = it->path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    std::error_code ec2;
    const bool isDir = it->is_directory(ec2);
    if (!isDir && !matchesFilter(it->path())) continue;
    m_entries.push_back({name, isDir});
  }
  std::sort(m_entries.begin(), m_entries.end(), [](const Entry& a, const Entry& b) {
    if (a.directory != b.directory) return a.directory;
    return a.name < b.name;
  });
}

std::optional<fs::path> PathDialog::draw() {
  const char* popupTitle = title(m_purpose);
  if (m_openRequested) {
    ImGui::OpenPopup(popupTitle);
    m_openRequested = false;
    m_visible = true;
    m_focusText = true;
    refreshListing();
  }
  if (!m_visible) return std::nullopt;

  std::optional<fs::path> result;
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x * 0.5f, vp->WorkPos.y + vp->WorkSize.y * 0.5f),
                          ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  ImGui::SetNextWindowSize(ImVec2(std::min(640.0f, vp->WorkSize.x - 40.0f), 0.0f), ImGuiCond_Appearing);
  if (!ImGui::BeginPopupModal(popupTitle, nullptr, ImGuiWindowFlags_NoSavedSettings)) {
    m_visible = false;
    return std::nullopt;
  }
  bool close = false;
  ImGui::TextUnformatted(isSave(m_purpose) ? "Save to:" : "File:");
  if (m_focusText) {
    ImGui::SetKeyboardFocusHere();
    m_focusText = false;
  }
  ImGui::SetNextItemWidth(-1.0f);
  bool accept = ImGui::InputText("##path", &m_text, ImGuiInputTextFlags_EnterReturnsTrue);
  if (folderOf(m_text) != m_listedDir) refreshListing();

  ImGui::TextDisabled("%s", m_listedDir.string().c_str());
  ImGui::BeginChild("##listing", ImVec2(0.0f, 14.0f * ImGui::GetTextLineHeightWithSpacing()), true);
  if (ImGui::Selectable("../", false)) {
    m_text = m_listedDir.parent_path().string() + "/";
    m_focusText = true;
  }
  for (const Entry& e : m_entries) {
    const std::string shown = e.directory ? e.name + "/" : e.name;
    const bool selected = !e.directory && fs::path(m_text).filename() == e.name;
    if (ImGui::Selectable(shown.c_str(), selected, ImGuiSelectableFlags_AllowDoubleClick)) {
      const fs::path full = m_listedDir / e.name;
      m_text = e.directory ? full.string() + "/" : full.string();
      if (!e.directory && ImGui::IsMouseDoubleClicked(0)) accept = true;
      m_focusText = e.directory;
    }
  }
  ImGui::EndChild();
  if (!m_listingError.empty()) ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.4f, 1.0f), "%s", m_listingError.c_str());

  if (ImGui::Button(isSave(m_purpose) ? "Save" : "Open", ImVec2(100.0f, 0.0f))) accept = true;
  ImGui::SameLine();
  if (ImGui::Button("Cancel", ImVec2(100.0f, 0.0f)) || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape), false))
    close = true;

  if (accept && !m_text.empty()) {
    const fs::path p = expandHome(m_text);
    std::error_code ec;
    if (fs::is_directory(p, ec)) {  // Enter on a folder opens it rather than returning it
      m_text = p.string();
      if (m_text.back() != '/') m_text += '/';
      m_focusText = true;
    } else {
      result = p;
      close = true;
    }
  }
  if (close) {
    ImGui::CloseCurrentPopup();
    m_visible = false;
  }
  ImGui::EndPopup();
  return result;
}

}  // namespace fish::editor
