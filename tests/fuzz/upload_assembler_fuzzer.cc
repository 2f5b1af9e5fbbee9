// Fuzzes UploadAssembler with the input read as a stream of messages (fuzz_input.h UploadOp) under
// small limits. Contract checked: every call returns OK, INVALID_ARGUMENT or RESOURCE_EXHAUSTED;
// the stream stops at the first error, as the server stops reading; Finish() succeeds only after
// a header and at least two accepted frames.
#include <cstdint>
#include <string>
#include <utility>

#include "server/ingest_stream.h"
#include "tests/fuzz/fuzz_input.h"

namespace gallop::fuzz {
namespace {

bool IsUploadError(const absl::Status& status) {
  return status.code() == absl::StatusCode::kInvalidArgument ||
         status.code() == absl::StatusCode::kResourceExhausted;
}

// Small enough that the seeds (testdata grid frames, about 370 bytes and 18 triangles each) cross
// every limit within a few frames.
server::UploadLimits FuzzLimits() {
  server::UploadLimits limits;
  limits.max_frames = 6;
  limits.max_vertices = 64;
  limits.max_frame_bytes = 1024;
  limits.max_upload_bytes = 2000;
  limits.max_voxels = 100;
  return limits;
}

}  // namespace
}  // namespace gallop::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace gallop::fuzz;
  static const gallop::server::UploadLimits limits = FuzzLimits();
  gallop::server::UploadAssembler assembler(limits);
  const absl::string_view input = AsText(data, size);
  bool has_header = false;
  int frames = 0;
  size_t pos = 0;
  while (pos < input.size()) {
    const auto op = static_cast<UploadOp>(static_cast<uint8_t>(input[pos++]) % 4);
    if (op == UploadOp::kEnd) break;
    if (op == UploadOp::kEmpty) {
      GALLOP_FUZZ_CHECK(IsUploadError(assembler.EmptyMessage()));
      return 0;
    }
    size_t length = 0;
    for (int b = 0; b < 2 && pos < input.size(); ++b) {
      length |= size_t{static_cast<uint8_t>(input[pos++])} << (8 * b);
    }
    std::string payload(input.substr(pos, length));
    pos += payload.size();
    const absl::Status status = op == UploadOp::kHeader ? assembler.AddHeader(std::move(payload))
                                                        : assembler.AddFrame(std::move(payload));
    if (!status.ok()) {
      GALLOP_FUZZ_CHECK(IsUploadError(status));
      return 0;
    }
    has_header |= op == UploadOp::kHeader;
    frames += op == UploadOp::kFrame ? 1 : 0;
  }
  absl::StatusOr<gallop::server::Upload> upload = std::move(assembler).Finish();
  if (!upload.ok()) {
    GALLOP_FUZZ_CHECK(IsUploadError(upload.status()));
    return 0;
  }
  GALLOP_FUZZ_CHECK(has_header && frames >= 2 && frames <= limits.max_frames);
  return 0;
}
