#pragma once
// A small modal for entering a file path (no native dialogs): a text field plus a listing of the folder it
// names, so a file can be typed, pasted or clicked. Enter or OK accepts, Escape or Cancel closes.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace fish::editor {

class PathDialog {
 public:
  enum class Purpose { OpenPhoto, OpenProject, SaveProject, ImportScribble, ExportScribble, OpenModel, SaveModel };

  // Opens the modal (in the next draw()) with `initial` in the text field.
  void open(Purpose purpose, const std::filesystem::path& initial);
  bool isOpen() const { return m_visible || m_openRequested; }
  // Draws the modal when open; returns the accepted path once (the modal is closed then).
  std::optional<std::filesystem::path> draw();
  Purpose purpose() const { return m_purpose; }

  static const char* title(Purpose p);
  static bool isSave(Purpose p) {
    return p == Purpose::SaveProject || p == Purpose::ExportScribble || p == Purpose::SaveModel;
  }

 private:
  struct Entry {
    std::string name;
    bool directory = false;
  };
  void refreshListing();
  bool matchesFilter(const std::filesystem::path& p) const;

  Purpose m_purpose = Purpose::OpenPhoto;
  std::string m_text;
  bool m_openRequested = false;
  bool m_visible = false;
  bool m_focusText = false;
  std::filesystem::path m_listedDir;   // folder the listing shows
  std::vector<Entry> m_entries;
  std::string m_listingError;
};

}  // namespace fish::editor
