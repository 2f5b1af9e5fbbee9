// What `gallop ingest` and `gallop query PATH` upload: one animation read from a user's path
// and turned into the Draco frames of the Ingest/Query stream framing (gallop.proto), plus the
// flags both commands share (frame rate, analysis options, Draco encoding) and the loop that
// streams the frames with progress.
#ifndef GALLOP_CLIENT_REMOTE_UPLOAD_H_
#define GALLOP_CLIENT_REMOTE_UPLOAD_H_

#include <grpcpp/support/sync_stream.h>

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "client/analysis_flags.h"
#include "client/remote/progress.h"
#include "core/io/read_options.h"
#include "gallop/v1/gallop.pb.h"

namespace CLI {
class App;
}  // namespace CLI

namespace gallop::client {

struct UploadFlags {
  // AnimationHeader.frame_rate, frames per second, > 0.
  double frame_rate = 30;
  // The flags of the options the header's AnalysisOptions carries (proto/analysis_option_fields.h);
  // the fields of the options not given stay unset and take the server's defaults.
  AnalysisFlagSet analysis;
  // DracoEncodeOptions::position_quantization_bits for inputs the client encodes (0: lossless).
  int draco_bits = 0;
  // --animation and --sample-rate (input_flags.h): how a glTF input becomes frames.
  DeformingMeshReadOptions read;
  // Progress on stderr: redrawn in place on a terminal unless quiet.
  bool quiet = false;
};

// Registers --frame-rate, the flag of every option gallop.v1.AnalysisOptions has a field for
// (--theta1, --theta2, --tau-s, --min-segment-voxels, --rest-frame; the option table's help and
// range, no default shown), --draco-bits, the input flags (--animation, --sample-rate) and
// -q/--quiet on `cmd`, bound to `flags`.
void AddUploadFlags(CLI::App* cmd, UploadFlags& flags);

// AnimationHeader with flags' frame rate and the options given (name and tags left empty).
v1::AnimationHeader MakeUploadHeader(const UploadFlags& flags);

struct UploadSource {
  // The path as the user gave it.
  std::string path;
  // Default display name: the file's stem or the folder's name.
  std::string name;
  // One Draco mesh bitstream per frame, in playback order.
  std::vector<std::string> frames;
  int num_vertices = 0;
  int num_triangles = 0;
  int64_t bytes = 0;
  // False when the frames are the .drc files of a folder, sent byte for byte (so exported
  // frames re-ingest to the same content hash); true when the client encoded them.
  bool encoded = false;
};

// Reads the animation at `path`: a folder of .drc frames is sent as it is (after a local decode
// that checks it, so a bad file fails here, named); anything else ReadDeformingMesh() accepts
// (a folder of .obj frames, an .obj/.pc2 pair, a .gltf/.glb or .fbx file read with flags.read) is
// encoded with EncodeDracoFrames() (edgebreaker; sequential when edgebreaker cannot keep every
// vertex). Every error message names `path`.
absl::StatusOr<UploadSource> LoadUploadSource(const std::string& path, const UploadFlags& flags);

// Writes one `Request` per frame of `frames` (set_frame) to `writer`, updating `progress` with
// `label`. Returns false when the stream broke (the caller's Finish() has the status); the
// caller half-closes (WritesDone) after a true return.
template <typename Request>
bool WriteFrames(grpc::ClientWriterInterface<Request>& writer,
                 const std::vector<std::string>& frames, ProgressLine& progress,
                 const std::string& label) {
  Request request;
  const int total = static_cast<int>(frames.size());
  for (int p = 0; p < total; ++p) {
    progress.Update(label, static_cast<double>(p) / total, absl::StrCat(p, "/", total, " frames"));
    request.set_frame(frames[p]);
    if (!writer.Write(request)) return false;
  }
  progress.Update(label, 1.0, absl::StrCat(total, "/", total, " frames, analysing"));
  return true;
}

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_UPLOAD_H_
