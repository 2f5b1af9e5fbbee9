#include "client/remote/progress.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace gallop::client {
namespace {

// Carriage return, then erase to the end of the line (ANSI).
constexpr char kClearLine[] = "\r\x1b[K";

}  // namespace

std::string FormatBar(double fraction, int width) {
  if (!(fraction >= 0)) fraction = 0;  // NaN reads as nothing done.
  fraction = std::min(fraction, 1.0);
  const int filled = static_cast<int>(std::floor(fraction * width));
  return absl::StrCat("[", std::string(filled, '#'), std::string(width - filled, '.'), "]");
}

bool StderrIsInteractive(bool quiet) { return !quiet && ::isatty(STDERR_FILENO) == 1; }

ProgressLine::ProgressLine(std::ostream& out, bool interactive)
    : out_(out), interactive_(interactive) {}

ProgressLine::~ProgressLine() { Clear(); }

void ProgressLine::Update(absl::string_view label, double fraction, absl::string_view detail) {
  if (!interactive_) return;
  std::string text = absl::StrCat(label, " ", FormatBar(fraction, 24), " ", detail);
  if (text == shown_) return;
  // A terminal redrawn per frame of a 20000-frame upload would spend more time drawing than
  // sending; a new label (the next file or stage) and the end are always shown.
  const auto now = std::chrono::steady_clock::now();
  if (label == label_ && fraction < 1 && now - drawn_at_ < std::chrono::milliseconds(50)) return;
  label_ = std::string(label);
  drawn_at_ = now;
  shown_ = std::move(text);
  out_ << kClearLine << shown_ << std::flush;
}

void ProgressLine::Note(absl::string_view line) {
  if (interactive_ && !shown_.empty()) out_ << kClearLine;
  out_ << line << "\n";
  if (interactive_ && !shown_.empty()) out_ << shown_;
  out_ << std::flush;
}

void ProgressLine::Clear() {
  if (!interactive_ || shown_.empty()) return;
  out_ << kClearLine << std::flush;
  shown_.clear();
}

}  // namespace gallop::client
