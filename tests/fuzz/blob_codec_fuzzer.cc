// Fuzzes the storage blob decoders (blob_codec.h); the first input byte picks the decoder
// (fuzz_input.h BlobKind), the rest is the blob. Contract checked: DATA_LOSS, or a value that
// meets the format's invariants and decodes again to itself after re-encoding.
#include <cstdint>
#include <string>
#include <vector>

#include "storage/blob_codec.h"
#include "tests/fuzz/fuzz_input.h"

namespace gallop::fuzz {
namespace {

using storage::DecodedDoubleMatrix;
using storage::DecodedGraph;

constexpr char kWhat[] = "fuzz blob";

template <typename T>
bool Rejected(const absl::StatusOr<T>& decoded) {
  if (decoded.ok()) return false;
  GALLOP_FUZZ_CHECK(decoded.status().code() == absl::StatusCode::kDataLoss);
  return true;
}

bool StrictlyAscendingNonNegative(const std::vector<int32_t>& values) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (values[i] < 0 || (i > 0 && values[i] <= values[i - 1])) return false;
  }
  return true;
}

void CheckIntList(absl::string_view blob) {
  auto values = storage::DecodeIntList(blob, kWhat);
  if (Rejected(values)) return;
  for (const int32_t v : *values) GALLOP_FUZZ_CHECK(v >= 0);
  auto again = storage::DecodeIntList(storage::EncodeIntList(*values), kWhat);
  GALLOP_FUZZ_CHECK(again.ok() && *again == *values);
}

void CheckAscendingList(absl::string_view blob) {
  auto values = storage::DecodeAscendingList(blob, kWhat);
  if (Rejected(values)) return;
  GALLOP_FUZZ_CHECK(StrictlyAscendingNonNegative(*values));
  auto again = storage::DecodeAscendingList(storage::EncodeAscendingList(*values), kWhat);
  GALLOP_FUZZ_CHECK(again.ok() && *again == *values);
}

void CheckGraph(absl::string_view blob) {
  auto decoded = storage::DecodeGraph(blob, kWhat);
  if (Rejected(decoded)) return;
  const Graph& g = decoded->graph;
  GALLOP_FUZZ_CHECK(StrictlyAscendingNonNegative(decoded->active_segments));
  GALLOP_FUZZ_CHECK(g.kinds.size() == g.sizes.size());
  for (const int32_t s : g.sizes) GALLOP_FUZZ_CHECK(s >= 0);
  for (size_t e = 0; e < g.edges.size(); ++e) {
    const auto [u, v] = g.edges[e];
    GALLOP_FUZZ_CHECK(0 <= u && u < v && v < g.num_nodes());
    GALLOP_FUZZ_CHECK(e == 0 || g.edges[e - 1] < g.edges[e]);
  }
  auto again = storage::DecodeGraph(storage::EncodeGraph(g, decoded->active_segments), kWhat);
  GALLOP_FUZZ_CHECK(again.ok() && again->graph == g &&
                    again->active_segments == decoded->active_segments);
}

void CheckDoubleMatrix(absl::string_view blob) {
  auto m = storage::DecodeDoubleMatrix(blob, kWhat);
  if (Rejected(m)) return;
  GALLOP_FUZZ_CHECK(m->rows >= 0 && m->cols >= 0);
  GALLOP_FUZZ_CHECK(m->values.size() ==
                    static_cast<size_t>(m->rows) * static_cast<size_t>(m->cols));
  // Encoding is exact, so the re-encoded blob must equal the input bit for bit whenever the input
  // used the shortest varints; comparing the decoded values covers the other inputs too.
  const std::string encoded = storage::EncodeDoubleMatrix(m->rows, m->cols, m->values);
  auto again = storage::DecodeDoubleMatrix(encoded, kWhat);
  GALLOP_FUZZ_CHECK(again.ok() && again->rows == m->rows && again->cols == m->cols);
  GALLOP_FUZZ_CHECK(storage::EncodeDoubleMatrix(again->rows, again->cols, again->values) ==
                    encoded);
}

}  // namespace
}  // namespace gallop::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gallop::fuzz;
  if (size == 0) return 0;
  const absl::string_view blob = AsText(data + 1, size - 1);
  switch (static_cast<BlobKind>(data[0] % 4)) {
    case BlobKind::kIntList:
      CheckIntList(blob);
      break;
    case BlobKind::kAscendingList:
      CheckAscendingList(blob);
      break;
    case BlobKind::kGraph:
      CheckGraph(blob);
      break;
    case BlobKind::kDoubleMatrix:
      CheckDoubleMatrix(blob);
      break;
  }
  return 0;
}
