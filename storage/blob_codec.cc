// Varint (LEB128) encodings of the store's integer arrays and key-frame graphs; see the format
// table in blob_codec.h. Footprints and node maps hold small or slowly rising numbers, so most
// values take one or two bytes instead of four.
#include "storage/blob_codec.h"

#include <cassert>
#include <limits>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/coding.h"

namespace gallop::storage {
namespace {

void PutVarint(std::string& out, uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
}

void PutAscendingBody(std::string& out, absl::Span<const int32_t> values) {
  PutVarint(out, values.size());
  int64_t previous = -1;
  for (int32_t v : values) {
    assert(v > previous && "ascending list must be strictly ascending and >= 0");
    // The first value is stored as is, later ones as gaps (>= 1).
    PutVarint(out, previous < 0 ? static_cast<uint64_t>(v) : static_cast<uint64_t>(v - previous));
    previous = v;
  }
}

// Reads varints from a blob, remembering the first error so call sites stay linear.
class Reader {
 public:
  Reader(absl::string_view blob, absl::string_view what) : blob_(blob), what_(what) {}

  absl::Status ReadVersion() {
    if (blob_.empty()) return Error("empty blob");
    const auto version = static_cast<uint8_t>(blob_[0]);
    if (version != kBlobFormatVersion) {
      return Error(absl::StrCat("unknown format version ", version, " (this build reads ",
                                kBlobFormatVersion, ")"));
    }
    pos_ = 1;
    return absl::OkStatus();
  }

  absl::StatusOr<uint64_t> Varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (pos_ >= blob_.size()) return Error("truncated varint");
      const auto byte = static_cast<uint8_t>(blob_[pos_++]);
      // The tenth byte carries bit 63 only: the shift would silently drop anything above it.
      if (shift == 63 && byte > 1) return Error("varint longer than 64 bits");
      v |= uint64_t{byte & 0x7fu} << shift;
      if ((byte & 0x80) == 0) return v;
    }
    return Error("varint longer than 64 bits");
  }

  absl::StatusOr<int32_t> Int32() {
    auto v = Varint();
    if (!v.ok()) return v.status();
    if (*v > static_cast<uint64_t>(std::numeric_limits<int32_t>::max())) {
      return Error(absl::StrCat("value ", *v, " out of int32 range"));
    }
    return static_cast<int32_t>(*v);
  }

  // A count that cannot exceed the bytes left (every element takes >= 1 byte), so a corrupt
  // count cannot trigger a huge allocation.
  absl::StatusOr<size_t> Count() {
    auto n = Varint();
    if (!n.ok()) return n.status();
    if (*n > blob_.size() - pos_) {
      return Error(absl::StrCat("count ", *n, " exceeds the ", blob_.size() - pos_, " bytes left"));
    }
    return static_cast<size_t>(*n);
  }

  absl::StatusOr<uint8_t> Byte() {
    if (pos_ >= blob_.size()) return Error("truncated");
    return static_cast<uint8_t>(blob_[pos_++]);
  }

  absl::StatusOr<std::vector<int32_t>> AscendingBody() {
    auto n = Count();
    if (!n.ok()) return n.status();
    std::vector<int32_t> values;
    values.reserve(*n);
    int64_t previous = -1;
    for (size_t i = 0; i < *n; ++i) {
      auto v = Varint();
      if (!v.ok()) return v.status();
      if (previous >= 0 && *v == 0) return Error("zero gap in an ascending list");
      // Bounding the gap first keeps previous + gap from wrapping around to a smaller value.
      if (*v > static_cast<uint64_t>(std::numeric_limits<int32_t>::max())) {
        return Error(absl::StrCat(previous < 0 ? "value " : "gap ", *v, " out of int32 range"));
      }
      const uint64_t value = previous < 0 ? *v : static_cast<uint64_t>(previous) + *v;
      if (value > static_cast<uint64_t>(std::numeric_limits<int32_t>::max())) {
        return Error(absl::StrCat("value ", value, " out of int32 range"));
      }
      values.push_back(static_cast<int32_t>(value));
      previous = static_cast<int64_t>(value);
    }
    return values;
  }

  // `n` raw little-endian binary64 values.
  absl::StatusOr<std::vector<double>> Doubles(uint64_t n) {
    if (n > (blob_.size() - pos_) / 8) {
      return Error(absl::StrCat(n, " doubles do not fit the ", blob_.size() - pos_, " bytes left"));
    }
    std::vector<double> values(static_cast<size_t>(n));
    for (double& v : values) {
      v = DecodeDouble(blob_.data() + pos_);
      pos_ += 8;
    }
    return values;
  }

  absl::Status ExpectEnd() {
    if (pos_ != blob_.size()) {
      return Error(absl::StrCat(blob_.size() - pos_, " trailing bytes"));
    }
    return absl::OkStatus();
  }

  absl::Status Error(absl::string_view problem) const {
    return absl::DataLossError(
        absl::StrCat(what_, ": ", problem, " at byte ", pos_, " of ", blob_.size()));
  }

 private:
  absl::string_view blob_;
  absl::string_view what_;
  size_t pos_ = 0;
};

}  // namespace

std::string EncodeIntList(absl::Span<const int32_t> values) {
  std::string out(1, static_cast<char>(kBlobFormatVersion));
  out.reserve(2 + values.size());
  PutVarint(out, values.size());
  for (int32_t v : values) {
    assert(v >= 0 && "int list values must be >= 0");
    PutVarint(out, static_cast<uint64_t>(v));
  }
  return out;
}

std::string EncodeAscendingList(absl::Span<const int32_t> values) {
  std::string out(1, static_cast<char>(kBlobFormatVersion));
  out.reserve(2 + values.size());
  PutAscendingBody(out, values);
  return out;
}

std::string EncodeGraph(const Graph& graph, absl::Span<const int32_t> active_segments) {
  assert(graph.kinds.size() == graph.sizes.size());
  std::string out(1, static_cast<char>(kBlobFormatVersion));
  PutAscendingBody(out, active_segments);
  PutVarint(out, graph.kinds.size());
  for (NodeKind kind : graph.kinds) out.push_back(static_cast<char>(kind));
  for (int32_t size : graph.sizes) {
    assert(size >= 0);
    PutVarint(out, static_cast<uint64_t>(size));
  }
  PutVarint(out, graph.edges.size());
  int32_t previous_u = 0;
  for (const auto& [u, v] : graph.edges) {
    assert(u >= previous_u && u < v && "edges must be sorted with u < v");
    PutVarint(out, static_cast<uint64_t>(u - previous_u));
    PutVarint(out, static_cast<uint64_t>(v - u));
    previous_u = u;
  }
  return out;
}

std::string EncodeDoubleMatrix(int rows, int cols, absl::Span<const double> values) {
  assert(rows >= 0 && cols >= 0 &&
         values.size() == static_cast<size_t>(rows) * static_cast<size_t>(cols));
  std::string out(1, static_cast<char>(kBlobFormatVersion));
  out.reserve(11 + 8 * values.size());
  PutVarint(out, static_cast<uint64_t>(rows));
  PutVarint(out, static_cast<uint64_t>(cols));
  for (double v : values) PutDouble(&out, v);
  return out;
}

absl::StatusOr<DecodedDoubleMatrix> DecodeDoubleMatrix(absl::string_view blob,
                                                       absl::string_view what) {
  Reader r(blob, what);
  if (absl::Status s = r.ReadVersion(); !s.ok()) return s;
  DecodedDoubleMatrix m;
  auto rows = r.Int32();
  if (!rows.ok()) return rows.status();
  auto cols = r.Int32();
  if (!cols.ok()) return cols.status();
  m.rows = *rows;
  m.cols = *cols;
  auto values = r.Doubles(static_cast<uint64_t>(m.rows) * static_cast<uint64_t>(m.cols));
  if (!values.ok()) return values.status();
  m.values = *std::move(values);
  if (absl::Status s = r.ExpectEnd(); !s.ok()) return s;
  return m;
}

absl::StatusOr<std::vector<int32_t>> DecodeIntList(absl::string_view blob, absl::string_view what) {
  Reader r(blob, what);
  if (absl::Status s = r.ReadVersion(); !s.ok()) return s;
  auto n = r.Count();
  if (!n.ok()) return n.status();
  std::vector<int32_t> values;
  values.reserve(*n);
  for (size_t i = 0; i < *n; ++i) {
    auto v = r.Int32();
    if (!v.ok()) return v.status();
    values.push_back(*v);
  }
  if (absl::Status s = r.ExpectEnd(); !s.ok()) return s;
  return values;
}

absl::StatusOr<std::vector<int32_t>> DecodeAscendingList(absl::string_view blob,
                                                         absl::string_view what) {
  Reader r(blob, what);
  if (absl::Status s = r.ReadVersion(); !s.ok()) return s;
  auto values = r.AscendingBody();
  if (!values.ok()) return values.status();
  if (absl::Status s = r.ExpectEnd(); !s.ok()) return s;
  return values;
}

absl::StatusOr<DecodedGraph> DecodeGraph(absl::string_view blob, absl::string_view what) {
  Reader r(blob, what);
  if (absl::Status s = r.ReadVersion(); !s.ok()) return s;
  DecodedGraph out;
  auto active = r.AscendingBody();
  if (!active.ok()) return active.status();
  out.active_segments = *std::move(active);

  auto num_nodes = r.Count();
  if (!num_nodes.ok()) return num_nodes.status();
  Graph& g = out.graph;
  g.kinds.reserve(*num_nodes);
  g.sizes.reserve(*num_nodes);
  for (size_t i = 0; i < *num_nodes; ++i) {
    auto kind = r.Byte();
    if (!kind.ok()) return kind.status();
    if (*kind > static_cast<uint8_t>(NodeKind::kDeformed)) {
      return r.Error(absl::StrCat("node ", i, " has unknown kind ", *kind));
    }
    g.kinds.push_back(static_cast<NodeKind>(*kind));
  }
  for (size_t i = 0; i < *num_nodes; ++i) {
    auto size = r.Int32();
    if (!size.ok()) return size.status();
    g.sizes.push_back(*size);
  }

  auto num_edges = r.Count();
  if (!num_edges.ok()) return num_edges.status();
  g.edges.reserve(*num_edges);
  int64_t u = 0;
  for (size_t i = 0; i < *num_edges; ++i) {
    auto du = r.Varint();
    if (!du.ok()) return du.status();
    auto dv = r.Varint();
    if (!dv.ok()) return dv.status();
    // Bounding the deltas first keeps the sums below far from overflow.
    const bool deltas_in_range = *du <= *num_nodes && *dv <= *num_nodes;
    if (deltas_in_range) u += static_cast<int64_t>(*du);
    const int64_t v = deltas_in_range ? u + static_cast<int64_t>(*dv) : -1;
    if (!deltas_in_range || *dv == 0 || v >= static_cast<int64_t>(*num_nodes)) {
      return r.Error(
          absl::StrCat("edge ", i, " (", u, ", ", v, ") out of range for ", *num_nodes, " nodes"));
    }
    if (!g.edges.empty() &&
        std::pair<int64_t, int64_t>(u, v) <=
            std::pair<int64_t, int64_t>(g.edges.back().first, g.edges.back().second)) {
      return r.Error(absl::StrCat("edge ", i, " is not after the previous one"));
    }
    g.edges.emplace_back(static_cast<int32_t>(u), static_cast<int32_t>(v));
  }
  if (absl::Status s = r.ExpectEnd(); !s.ok()) return s;
  return out;
}

}  // namespace gallop::storage
