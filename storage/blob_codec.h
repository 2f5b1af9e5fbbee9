// Compact, versioned binary encodings of the per-animation arrays the store keeps as BLOBs:
// integer lists as LEB128 varints (ascending lists as gaps), and key-frame graphs. Every blob
// starts with a one-byte format version so later formats can be read next to old ones; a
// decoder rejects versions it does not know. Encoding and decoding are O(size).
//
// Formats (version 1; "varint" = unsigned LEB128, "n" = element count as a varint):
//   int list:       0x01, n, value...              (each value >= 0)
//   ascending list: 0x01, n, first, gap...         (strictly ascending, values >= 0, gap >= 1)
//   graph:          0x01, active segments as an ascending list body (n, first, gap...),
//                   num_nodes, kinds (one byte each: 0 rigid, 1 deformed), sizes (varints),
//                   num_edges, per edge (u - previous u, v - u) with edges sorted by (u, v).
//   double matrix:  0x01, rows, cols, rows x cols IEEE-754 binary64 values, little-endian,
//                   row-major (exact: what was stored reads back bit for bit).
#ifndef GALLOP_STORAGE_BLOB_CODEC_H_
#define GALLOP_STORAGE_BLOB_CODEC_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "core/graph.h"

namespace gallop::storage {

inline constexpr uint8_t kBlobFormatVersion = 1;

// Every value must be >= 0 (asserted; the store validates before encoding).
std::string EncodeIntList(absl::Span<const int32_t> values);
// Values must be >= 0 and strictly ascending (asserted).
std::string EncodeAscendingList(absl::Span<const int32_t> values);
// `graph` must satisfy the Graph invariants (edges u < v, sorted, unique, in range) and
// `active_segments` must be ascending and >= 0 (asserted).
std::string EncodeGraph(const Graph& graph, absl::Span<const int32_t> active_segments);

// `values` holds rows x cols entries, row-major (asserted).
std::string EncodeDoubleMatrix(int rows, int cols, absl::Span<const double> values);

// Decoders return DATA_LOSS naming `what` (e.g. "animation 12 key frame 3 graph") and the byte
// offset when the blob is truncated, has trailing bytes, an unknown version, or a value out of
// int32 range or out of order.
absl::StatusOr<std::vector<int32_t>> DecodeIntList(absl::string_view blob, absl::string_view what);
absl::StatusOr<std::vector<int32_t>> DecodeAscendingList(absl::string_view blob,
                                                         absl::string_view what);

struct DecodedGraph {
  Graph graph;
  std::vector<int32_t> active_segments;
};
absl::StatusOr<DecodedGraph> DecodeGraph(absl::string_view blob, absl::string_view what);

struct DecodedDoubleMatrix {
  int rows = 0;
  int cols = 0;
  std::vector<double> values;  // row-major
};
absl::StatusOr<DecodedDoubleMatrix> DecodeDoubleMatrix(absl::string_view blob,
                                                       absl::string_view what);

}  // namespace gallop::storage

#endif  // GALLOP_STORAGE_BLOB_CODEC_H_
