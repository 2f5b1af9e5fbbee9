// Draco bitstreams <-> DeformingMesh: one Draco mesh bitstream per frame, every frame over the same
// connectivity. The only unit of the project that includes Draco (in draco_frames.cc).
#ifndef GALLOP_CORE_IO_DRACO_FRAMES_H_
#define GALLOP_CORE_IO_DRACO_FRAMES_H_

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/types.h"

namespace gallop {

// Draco's two mesh connectivity codecs.
enum class DracoMethod {
  // Compact connectivity (about 2 bits per triangle) with parallelogram position prediction;
  // reorders vertices and triangles, splits non-manifold vertices and drops vertices that no
  // triangle uses (EncodeDracoFrames() rejects such meshes for this method).
  kEdgebreaker,
  // Stores the face list as is and keeps point order; about 3x larger at the same quantization.
  kSequential,
};

// How EncodeDracoFrames() compresses each frame. Defaults chosen by measurement on horse-gallop
// (48 frames, 8431 vertices; tests/bench/draco_decode_bench.cc reproduces sizes and errors).
struct DracoEncodeOptions {
  // Bits per coordinate of the position grid, 1..30, or 0 to store the float32 positions
  // losslessly (no quantization, no prediction). Draco spans the grid over each frame's own
  // bounding box, so the error (at most half a step, extent / (2^bits - 1) / 2 per axis) changes
  // from frame to frame and reads as deformation to previous-pose strain: on horse-gallop, 16 bits
  // flip 3326 of 59277 'deformed' voxel labels (thesis method), 20 bits flip 48 (max error 6e-5 of
  // the mean edge, 46 KB/frame), lossless flips none (103 KB/frame) and decodes fastest. Default 0:
  // results then do not depend on whether the user sent OBJ, PC2 or Draco. 20 is the compact
  // choice.
  int position_quantization_bits = 0;
  // Draco compression level 0..10 (10 = smallest and slowest to encode and decode); Draco's
  // encoding and decoding speed options are set to 10 - level. Default 3: on horse-gallop,
  // lossless, it decodes in 0.9 ms/frame against 2.1 at Draco's usual 7, for 1.8% more bytes
  // (levels 0-3 use the standard edgebreaker connectivity coder, 4 and up the valence one).
  int compression_level = 3;
  // Connectivity codec. Default kEdgebreaker: half the size of kSequential lossless (a third at
  // 20 bits), though kSequential decodes faster (0.4 ms/frame lossless on horse-gallop).
  DracoMethod method = DracoMethod::kEdgebreaker;
};

// One Draco mesh bitstream per frame of `mesh`, in frame order (size mesh.num_frames()). Every
// frame carries the same attribute layout: positions, and a generic int32 per-point attribute
// that holds each point's vertex index in `mesh` in frame 0 (zeros, which cost a few bytes, in
// later frames: the same layout makes Draco emit the same vertex and face order in every frame).
// Vertices that no triangle uses: kSequential keeps them, kEdgebreaker would drop them, so it
// rejects the mesh instead; decode(encode(m)) therefore always has m's vertex count.
// Errors: INVALID_ARGUMENT for options out of range, with kEdgebreaker a vertex that no triangle
// uses (named), more vertices than 3 * triangles (Draco's decoder refuses such a stream);
// INTERNAL when Draco fails to encode.
// Thread-safe; encodes frames in parallel.
absl::StatusOr<std::vector<std::string>> EncodeDracoFrames(const DeformingMesh& mesh,
                                                           const DracoEncodeOptions& options = {});

// Decodes one bitstream per frame into a DeformingMesh. When frame 0 carries the vertex-index
// attribute written by EncodeDracoFrames(), vertex i of the result is vertex i of the encoded mesh
// (points that edgebreaker split from one non-manifold vertex are merged back); otherwise the
// vertices are Draco's decoded points in decode order. Triangles keep Draco's decode order.
// Positions are read through each point's mapped attribute value and converted to float.
// original_vertex_ids() of the result is empty (vertex numbering already is the user's).
// Errors (INVALID_ARGUMENT, "<source>: frame p ..."): no frames, bytes Draco cannot decode (or
// that hold a point cloud), no 3-component position attribute, a frame whose point or face count
// differs from frame 0 ("frame 12 has 5120 faces, expected 5122"), a frame whose face list differs
// ("frame 12: connectivity differs from frame 0 at face 37"), vertex indices in frame 0 that are
// out of range or leave a vertex out, and whatever DeformingMesh::Create rejects (one frame, ...).
// The mesh's source is `source`.
absl::StatusOr<DeformingMesh> DecodeDracoFrames(absl::Span<const std::string> frames,
                                                std::string source = "");

// Decodes an upload one frame at a time, as its frames arrive, with the checks of
// DecodeDracoFrames(): a fault in frame p is reported when frame p is added, and memory grows
// only with frames that decoded (the positions, 12 bytes per vertex and frame, plus frame 0's
// decoded mesh). Not thread-safe.
class DracoFrameDecoder {
 public:
  // `source` prefixes messages ("<source>: frame p ..."). A frame with more than
  // `max_vertices` vertices or `max_triangles` triangles (as decoded, or as its header declares
  // them before Draco sizes anything by them) is RESOURCE_EXHAUSTED naming the limit's flag.
  explicit DracoFrameDecoder(std::string source, int max_vertices = 0x7fffffff,
                             std::string max_vertices_flag = "max_vertices",
                             int64_t max_triangles = int64_t{0x7fffffff},
                             std::string max_triangles_flag = "max_triangles");
  ~DracoFrameDecoder();
  DracoFrameDecoder(DracoFrameDecoder&&) noexcept;
  DracoFrameDecoder& operator=(DracoFrameDecoder&&) noexcept;

  // Decodes the next frame (number frames()) and appends its positions. Errors as
  // DecodeDracoFrames() for that frame, plus the vertex limit at frame 0; after an error the
  // decoder takes no more frames (FAILED_PRECONDITION).
  absl::Status Add(std::string_view bytes);
  // The mesh of every frame added; errors as DeformingMesh::Create (fewer than 2 frames, ...).
  // The decoder is empty afterwards.
  absl::StatusOr<DeformingMesh> Finish();

  int frames() const { return frames_; }
  // Of frame 0; 0 before it is added.
  int num_vertices() const;
  int num_triangles() const;
  // Bytes that one more frame adds to what the decoder holds (its positions).
  int64_t bytes_per_frame() const;

 private:
  struct State;
  absl::Status CheckDeclaredCounts(std::string_view bytes, int p) const;

  std::string source_;
  int max_vertices_;
  std::string max_vertices_flag_;
  int64_t max_triangles_;
  std::string max_triangles_flag_;
  int frames_ = 0;
  bool failed_ = false;
  std::unique_ptr<State> state_;
};

// Reads each file as one frame, in the given order, and decodes them as DecodeDracoFrames() does;
// messages name the file of the frame at fault. NOT_FOUND for a missing file.
absl::StatusOr<DeformingMesh> ReadDracoFrames(absl::Span<const std::filesystem::path> files);

// ReadDracoFrames() on the .drc files (any case) of `dir`, ordered by the last number in their
// names (frame_2 before frame_10). NOT_FOUND for a missing folder; INVALID_ARGUMENT when it holds
// no .drc file, a name without a number, or two files with the same number. The source is `dir`.
absl::StatusOr<DeformingMesh> ReadDracoFolder(const std::filesystem::path& dir);

// Encodes `mesh` with EncodeDracoFrames() and writes frame p to dir/frame_<p, 4 digits>.drc,
// creating `dir` if needed. FAILED_PRECONDITION when `dir` already holds .drc files (they would be
// read back as extra frames); encode errors as EncodeDracoFrames(); I/O errors name the file.
absl::Status WriteDracoFolder(const DeformingMesh& mesh, const std::filesystem::path& dir,
                              const DracoEncodeOptions& options = {});

}  // namespace gallop

#endif  // GALLOP_CORE_IO_DRACO_FRAMES_H_
