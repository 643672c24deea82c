#pragma once
// Desktop entry point of the editor (what `fishmodel` and `fishmodel edit PATH` run).
#include <filesystem>
#include <optional>

namespace fish::editor {

// Opens a 1280x800 window titled "fishmodel", opens `input` as a project (*.fishproj), a model (*.glb, editable, in
// the model stage) or a photo (any format seg::loadPhoto reads), and runs the UI until the user quits; returns 0 then. An input that cannot be opened is
// reported in the status bar (the editor opens with an empty document); an input that does not exist prints one
// line to stderr and returns 66 (EX_NOINPUT) before any window opens. A window or GL failure prints one line and
// returns the fish::Error's exit status.
//
// Environment, for tests and scripted screenshots:
//   FISHMODEL_EXIT_AFTER_FRAMES=N   quit after N frames
//   FISHMODEL_TEST_SAVE_ON_EXIT=P   on quit, write the project to P (io::saveProject) and skip the
//                                   unsaved-changes question
//   FISHMODEL_TEST_STATE=P          keep P (JSON, written atomically when it changes) describing the canvas rectangle
//                                   in window pixels, the photo->window mapping, the stroke count and whether a
//                                   segmentation job is running:
//                                   {"canvas":[x,y,w,h],"zoom":z,"offset":[ox,oy],"photo":[w,h],"strokes":n,
//                                    "segmented":n,"busy":b,"dialog":"title of the open modal or empty",
//                                    "stage":"segmentation"|"model","model":b}
//                                   window pixel = canvas xy + offset + photo pixel * zoom
int runEditor(const std::optional<std::filesystem::path>& input);

}  // namespace fish::editor
