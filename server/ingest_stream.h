// The framing shared by Ingest and Query uploads: one header, then Draco frames in order (see
// gallop.proto). UploadAssembler checks the order, enforces the server's limits as each frame
// arrives (so an oversized upload is refused at the frame that crosses a limit, before the rest
// is buffered), hashes the frames as they stream in (storage/content_hash.h) and decodes each
// frame on arrival (core/io/draco_frames.h DracoFrameDecoder), so a fault in frame p is reported
// when frame p arrives and the analysis starts from decoded positions. Cost: O(bytes) for the
// hash plus one Draco decode per frame, overlapped with receiving the next.
#ifndef GALLOP_SERVER_INGEST_STREAM_H_
#define GALLOP_SERVER_INGEST_STREAM_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/io/draco_frames.h"
#include "core/types.h"
#include "server/upload_budget.h"
#include "storage/content_hash.h"

namespace gallop::server {

// Per-upload limits; each is checked as frames arrive and exceeding one is RESOURCE_EXHAUSTED
// naming the limit's flag and the frame at which it was crossed.
struct UploadLimits {
  // Frames per upload, >= 2. Default 20000.
  int max_frames = 20000;
  // Vertices per frame, >= 3. Default 2 000 000.
  int max_vertices = 2'000'000;
  // Bytes of one Draco frame (one stream message), >= 1. Default 64 MiB.
  int64_t max_frame_bytes = int64_t{64} << 20;
  // Bytes of all frames of one upload, >= 1. Default 1 GiB.
  int64_t max_upload_bytes = int64_t{1} << 30;
  // Frames x triangles of one upload, >= 1: the analysis holds two float matrices of this size,
  // so this bounds its memory (8 bytes per voxel). Default 100 000 000 (800 MB).
  int64_t max_voxels = 100'000'000;
};

// The upload once its stream ended well.
struct Upload {
  // In arrival (= playback) order, at least 2.
  std::vector<std::string> frames;
  // The frames decoded; always set.
  std::optional<DeformingMesh> mesh;
  // Time spent decoding the frames as they arrived.
  double decode_seconds = 0;
  // storage::ContentHash(frames).
  std::string content_hash;
  int64_t bytes = 0;
  // Of frame 0, as decoded on arrival.
  int num_vertices = 0;
  int num_triangles = 0;
};

// Consumes one upload stream message by message. Messages are numbered from 0 in arrival
// order; the caller reports each as a header, a frame or an empty message. Not thread-safe (one
// stream is read by one thread).
class UploadAssembler {
 public:
  // `limits` and `budget` must outlive the assembler. With a budget, every frame's bytes and its
  // decoded positions are taken from it as the frame arrives (RESOURCE_EXHAUSTED naming
  // --max-buffered-bytes when it is spent) and given back when the assembler is destroyed, so
  // keep the assembler alive as long as the upload's frames are held.
  explicit UploadAssembler(const UploadLimits& limits, UploadBudget* budget = nullptr);
  ~UploadAssembler();
  UploadAssembler(const UploadAssembler&) = delete;
  UploadAssembler& operator=(const UploadAssembler&) = delete;

  // The next message was a header; `source` prefixes decode errors from then on ("upload
  // 'horse'"). INVALID_ARGUMENT unless it is message 0.
  absl::Status AddHeader(std::string source);
  // The next message held a frame. INVALID_ARGUMENT when no header came first or the bytes do
  // not decode to a frame of the same mesh as frame 0 (the message names the frame);
  // RESOURCE_EXHAUSTED for a limit.
  absl::Status AddFrame(std::string frame);
  // The next message held neither a header nor a frame: INVALID_ARGUMENT naming it.
  absl::Status EmptyMessage() const;
  // The stream ended. INVALID_ARGUMENT when it held no header or fewer than two frames.
  absl::StatusOr<Upload> Finish() &&;

  int frames_received() const { return static_cast<int>(upload_.frames.size()); }

 private:
  // Takes `bytes` held for frame `frame` from budget_, if any.
  absl::Status TakeFromBudget(int frame, int64_t bytes);

  const UploadLimits& limits_;
  UploadBudget* const budget_;
  int64_t taken_ = 0;  // from budget_
  DracoFrameDecoder decoder_;
  std::string source_;
  int messages_ = 0;
  bool has_header_ = false;
  storage::ContentHasher hasher_;
  Upload upload_;
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_INGEST_STREAM_H_
