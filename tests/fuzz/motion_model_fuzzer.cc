// Fuzzes MotionModel::Deserialize() twice per input: on the bytes as given (checksum and trailing
// bytes included) and with a valid CRC-32 appended, so mutations reach every field instead of
// stopping at the checksum. Contract checked: DATA_LOSS or a model that labels a small graph inside
// [0, num_clusters()) and serializes back to the same bytes; a blob of an older format version
// serializes to a current one that reads back to the same bytes.
#include <cstdint>
#include <string>
#include <string_view>

#include "core/coding.h"
#include "core/similarity/motion_model.h"
#include "tests/fuzz/fuzz_input.h"

namespace gallop::fuzz {
namespace {

// Labelling costs an edit distance per prototype, exponential in the node count for exact GED,
// so only models with small prototypes are labelled (the blob decides the GED mode).
constexpr int kMaxLabelledPrototypeNodes = 8;

Graph SmallGraph() {
  Graph g;
  g.kinds = {NodeKind::kDeformed, NodeKind::kRigid, NodeKind::kRigid};
  g.sizes = {4, 2, 1};
  g.edges = {{0, 1}, {1, 2}};
  return g;
}

// The format version stored after the 8-byte magic (little-endian), 0 when the blob is shorter.
uint32_t BlobVersion(std::string_view blob) {
  constexpr size_t kMagicSize = 8;
  if (blob.size() < kMagicSize + 4) return 0;
  return DecodeFixed32(blob.data() + kMagicSize);
}

void CheckModel(std::string_view blob) {
  absl::StatusOr<MotionModel> model = MotionModel::Deserialize(blob);
  if (!model.ok()) {
    GALLOP_FUZZ_CHECK(model.status().code() == absl::StatusCode::kDataLoss);
    return;
  }
  const std::string serialized = model->Serialize();
  if (BlobVersion(blob) == MotionModel::kFormatVersion) {
    GALLOP_FUZZ_CHECK(serialized == blob);
  } else {
    absl::StatusOr<MotionModel> upgraded = MotionModel::Deserialize(serialized);
    GALLOP_FUZZ_CHECK(upgraded.ok() && upgraded->Serialize() == serialized);
  }
  for (const Graph& prototype : model->prototypes()) {
    if (prototype.num_nodes() > kMaxLabelledPrototypeNodes) return;
  }
  const int label = model->Label(SmallGraph());
  GALLOP_FUZZ_CHECK(label >= 0 && label < model->num_clusters());
}

}  // namespace
}  // namespace gallop::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gallop::fuzz;
  const absl::string_view input = AsText(data, size);
  CheckModel(std::string_view(input.data(), input.size()));
  CheckModel(WithCrc32(input));
  return 0;
}
