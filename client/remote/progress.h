// Progress of long remote work (frames streamed, files ingested, training stages) on stderr.
// On a terminal one status line is redrawn in place; otherwise (a log file, a CI job) only
// permanent lines are written, so logs stay readable.
#ifndef GALLOP_CLIENT_REMOTE_PROGRESS_H_
#define GALLOP_CLIENT_REMOTE_PROGRESS_H_

#include <chrono>
#include <cstdint>
#include <ostream>
#include <string>

#include "absl/strings/string_view.h"

namespace gallop::client {

// "[#########...........]" of `width` cells for done/total (clamped to [0, 1]; total <= 0 reads
// as empty).
std::string FormatBar(double fraction, int width);

// Whether commands should redraw progress in place: stderr is a terminal and `quiet` is off.
bool StderrIsInteractive(bool quiet);

class ProgressLine {
 public:
  // `out` must outlive the object. `interactive`: redraw a status line in place; otherwise
  // Update() writes nothing and only Note() lines appear.
  ProgressLine(std::ostream& out, bool interactive);
  // Clears the status line.
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // Shows "<label> [####....] <detail>" for `fraction` in [0, 1]. Redraws only when the text
  // changes, and at most every 50 ms unless the label changes or fraction reaches 1, so callers
  // may call it per frame.
  void Update(absl::string_view label, double fraction, absl::string_view detail);
  // A permanent line (the status line, if shown, is cleared first and redrawn after).
  void Note(absl::string_view line);
  // Removes the status line.
  void Clear();

  bool interactive() const { return interactive_; }

 private:
  std::ostream& out_;
  bool interactive_;
  std::string shown_;
  std::string label_;
  std::chrono::steady_clock::time_point drawn_at_;
};

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_PROGRESS_H_
