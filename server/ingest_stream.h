// The framing shared by Ingest and Query uploads: one header, then Draco frames in order (see
// gallop.proto). UploadAssembler checks the order, enforces the server's limits as each frame
// arrives (so an oversized upload is refused at the frame that crosses a limit, before the rest
// is buffered), hashes the frames as they stream in (storage/content_hash.h) and decodes frame 0
// on arrival to learn the vertex and triangle counts the limits need. Cost: O(bytes) for the
// hash plus two decodes of frame 0; the full decode happens after the stream ends.
#ifndef GALLOP_SERVER_INGEST_STREAM_H_
#define GALLOP_SERVER_INGEST_STREAM_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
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
  // `limits` must outlive the assembler.
  explicit UploadAssembler(const UploadLimits& limits);

  // The next message was a header; `source` prefixes decode errors from then on ("upload
  // 'horse'"). INVALID_ARGUMENT unless it is message 0.
  absl::Status AddHeader(std::string source);
  // The next message held a frame. INVALID_ARGUMENT when no header came first or (frame 0 only)
  // the bytes do not decode to a valid mesh frame; RESOURCE_EXHAUSTED for a limit.
  absl::Status AddFrame(std::string frame);
  // The next message held neither a header nor a frame: INVALID_ARGUMENT naming it.
  absl::Status EmptyMessage() const;
  // The stream ended. INVALID_ARGUMENT when it held no header or fewer than two frames.
  absl::StatusOr<Upload> Finish() &&;

  int frames_received() const { return static_cast<int>(upload_.frames.size()); }

 private:
  const UploadLimits& limits_;
  std::string source_;
  int messages_ = 0;
  bool has_header_ = false;
  storage::ContentHasher hasher_;
  Upload upload_;
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_INGEST_STREAM_H_
