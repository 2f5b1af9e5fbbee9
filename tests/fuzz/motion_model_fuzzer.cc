// Fuzzes MotionModel::Deserialize() twice per input: on the bytes as given (checksum and trailing
// bytes included) and with a valid CRC-32 appended, so mutations reach every field instead of
// stopping at the checksum. Contract checked: DATA_LOSS or a model that serializes back to the
// same bytes and labels a small graph inside [0, num_clusters()).
#include <cstdint>
#include <string>
#include <string_view>

#include "core/motion_model.h"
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

void CheckModel(std::string_view blob) {
  absl::StatusOr<MotionModel> model = MotionModel::Deserialize(blob);
  if (!model.ok()) {
    GALLOP_FUZZ_CHECK(model.status().code() == absl::StatusCode::kDataLoss);
    return;
  }
  GALLOP_FUZZ_CHECK(model->Serialize() == blob);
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
