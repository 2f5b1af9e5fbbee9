#include "server/ingest_stream.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "core/io/draco_frames.h"
#include "core/status_macros.h"
#include "core/status_util.h"

namespace gallop::server {

namespace {

// The decoder of one upload named `source`, under `limits`. An animation has at least 2 frames,
// so a frame may hold max_voxels / 2 triangles.
DracoFrameDecoder UploadDecoder(std::string source, const UploadLimits& limits) {
  return DracoFrameDecoder(std::move(source), limits.max_vertices, "--max-vertices",
                           limits.max_voxels / 2, "--max-voxels");
}

}  // namespace

UploadAssembler::UploadAssembler(const UploadLimits& limits, UploadBudget* budget)
    : limits_(limits), budget_(budget), decoder_(UploadDecoder("", limits)) {}

UploadAssembler::~UploadAssembler() {
  if (budget_ != nullptr) budget_->Give(taken_);
}

absl::Status UploadAssembler::AddHeader(std::string source) {
  const int message = messages_++;
  if (message != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("header missing or out of order: message ", message,
                     " is a header, but only the first message may carry one (",
                     upload_.frames.size(), " frame(s) received before it)"));
  }
  has_header_ = true;
  source_ = std::move(source);
  decoder_ = UploadDecoder(source_, limits_);
  return absl::OkStatus();
}

absl::Status UploadAssembler::AddFrame(std::string frame) {
  const int message = messages_++;
  const int p = static_cast<int>(upload_.frames.size());
  if (!has_header_) {
    return absl::InvalidArgumentError(
        absl::StrCat("header missing or out of order: message ", message,
                     " is a frame, but the first message must carry the header"));
  }
  if (p >= limits_.max_frames) {
    return WithLimit(absl::ResourceExhaustedError(absl::StrCat(
                         "frame ", p, ": the upload has more than ", limits_.max_frames,
                         " frames, the server's limit (--max-frames)")),
                     "--max-frames", limits_.max_frames);
  }
  const int64_t size = static_cast<int64_t>(frame.size());
  if (size > limits_.max_frame_bytes) {
    return WithLimit(absl::ResourceExhaustedError(absl::StrCat(
                         "frame ", p, " is ", size, " bytes, over the per-frame limit of ",
                         limits_.max_frame_bytes, " bytes (--max-message-bytes)")),
                     "--max-message-bytes", limits_.max_frame_bytes);
  }
  if (upload_.bytes + size > limits_.max_upload_bytes) {
    return WithLimit(absl::ResourceExhaustedError(
                         absl::StrCat("frame ", p, ": the upload reaches ", upload_.bytes + size,
                                      " bytes, over the limit of ", limits_.max_upload_bytes,
                                      " bytes per upload (--max-upload-bytes)")),
                     "--max-upload-bytes", limits_.max_upload_bytes);
  }
  // The frame's bytes and (once frame 0 told the vertex count) its decoded positions; frame 0's
  // own positions are known only after its decode, which Draco bounds by the frame's size.
  GALLOP_RETURN_IF_ERROR(TakeFromBudget(p, size + decoder_.bytes_per_frame()));
  const absl::Time decode_start = absl::Now();
  GALLOP_RETURN_IF_ERROR(decoder_.Add(frame));
  upload_.decode_seconds += absl::ToDoubleSeconds(absl::Now() - decode_start);
  if (p == 0) {
    upload_.num_vertices = decoder_.num_vertices();
    upload_.num_triangles = decoder_.num_triangles();
    GALLOP_RETURN_IF_ERROR(TakeFromBudget(p, decoder_.bytes_per_frame()));
  }
  if (static_cast<int64_t>(p + 1) * upload_.num_triangles > limits_.max_voxels) {
    return WithLimit(
        absl::ResourceExhaustedError(absl::StrCat(
            "frame ", p, ": ", p + 1, " frames x ", upload_.num_triangles,
            " triangles exceed the limit of ", limits_.max_voxels, " voxels (--max-voxels)")),
        "--max-voxels", limits_.max_voxels);
  }
  hasher_.AddFrame(frame);
  upload_.bytes += size;
  upload_.frames.push_back(std::move(frame));
  return absl::OkStatus();
}

absl::Status UploadAssembler::TakeFromBudget(int frame, int64_t bytes) {
  if (budget_ == nullptr) return absl::OkStatus();
  if (!budget_->TryTake(bytes)) {
    return WithLimit(absl::ResourceExhaustedError(absl::StrCat(
                         "frame ", frame, ": uploads in flight hold ", budget_->used(), " bytes; ",
                         bytes, " more would pass the server's limit of ", budget_->capacity(),
                         " bytes (--max-buffered-bytes); retry later")),
                     "--max-buffered-bytes", budget_->capacity());
  }
  taken_ += bytes;
  return absl::OkStatus();
}

absl::Status UploadAssembler::EmptyMessage() const {
  return absl::InvalidArgumentError(
      absl::StrCat("message ", messages_, " carries neither a header nor a frame"));
}

absl::StatusOr<Upload> UploadAssembler::Finish() && {
  if (!has_header_) {
    return absl::InvalidArgumentError(
        "header missing or out of order: the stream ended without a header");
  }
  if (upload_.frames.size() < 2) {
    return absl::InvalidArgumentError(absl::StrCat("the upload has ", upload_.frames.size(),
                                                   " frame(s); an animation needs at least 2"));
  }
  upload_.content_hash = hasher_.Finish();
  GALLOP_ASSIGN_OR_RETURN(upload_.mesh, decoder_.Finish());
  return std::move(upload_);
}

}  // namespace gallop::server
