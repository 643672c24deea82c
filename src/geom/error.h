#pragma once
// Errors that reach the user. Every layer throws fish::Error with a one-line, human-readable message and an
// exit status in the sysexits(3) range, so the CLI can print e.what() and exit with code() unchanged and the
// editor can show the message in its status bar.
#include <stdexcept>
#include <string>

namespace fish {

enum class ExitCode : int {
  Ok = 0,
  Usage = 64,      // EX_USAGE: bad command line
  DataErr = 65,    // EX_DATAERR: input exists but is wrong (bad image, bad scribble, empty result, ...)
  NoInput = 66,    // EX_NOINPUT: input file missing or unreadable
  Unavailable = 69, // EX_UNAVAILABLE: a needed service (a display, a GL driver) is missing
  Software = 70,   // EX_SOFTWARE: internal error (a bug)
  OsErr = 71,      // EX_OSERR: the system refused a resource (out of memory, cannot start a thread)
  CantCreate = 73, // EX_CANTCREAT: output cannot be written
  IoErr = 74,      // EX_IOERR: write failed part way
  Cancelled = 75,  // EX_TEMPFAIL: the user cancelled long work, or a lock was not granted in time (retry)
};

class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), m_code(code) {}
  ExitCode code() const { return m_code; }
  int exitStatus() const { return static_cast<int>(m_code); }

 private:
  ExitCode m_code;
};

}  // namespace fish
