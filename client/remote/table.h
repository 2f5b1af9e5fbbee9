// Plain-text tables for the remote commands' output: a header row, a rule, and rows whose
// columns are padded to the widest cell (widths counted in UTF-8 code points, so names with
// accents still line up).
#ifndef GALLOP_CLIENT_REMOTE_TABLE_H_
#define GALLOP_CLIENT_REMOTE_TABLE_H_

#include <string>
#include <vector>

#include "absl/strings/string_view.h"

namespace gallop::client {

struct TableColumn {
  std::string header;
  // Right-aligned (numbers) or left-aligned (names, ranges).
  bool right = false;
};

class TextTable {
 public:
  explicit TextTable(std::vector<TableColumn> columns);

  // One row; missing trailing cells are empty, extra cells are dropped.
  void AddRow(std::vector<std::string> cells);
  int num_rows() const { return static_cast<int>(rows_.size()); }

  // Header, a rule of dashes, then the rows; columns separated by two spaces, no trailing
  // blanks, every line ending in '\n'.
  std::string Format() const;

 private:
  std::vector<TableColumn> columns_;
  std::vector<std::vector<std::string>> rows_;
};

// Code points of UTF-8 `text` (bytes that do not continue a sequence).
int DisplayWidth(absl::string_view text);

// "3-17" for an inclusive frame range, "5" when first == last.
std::string FormatFrameRange(int first, int last);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_TABLE_H_
