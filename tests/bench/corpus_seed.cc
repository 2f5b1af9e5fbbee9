#include "tests/bench/corpus_seed.h"

#include <algorithm>
#include <cstdio>

#include "absl/strings/str_cat.h"
#include "core/io/draco_frames.h"
#include "core/io/pc2.h"
#include "tests/server/gallopd_harness.h"

namespace gallop::bench {
namespace {

absl::Status Failed(const std::string& what, const grpc::Status& status) {
  return absl::InternalError(absl::StrCat(what, ": ", status.error_message()));
}

// The OBJ + PC2 pairs of `dir`, by name.
std::vector<std::filesystem::path> RealClips(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> clips;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::filesystem::path& p = entry.path();
    if (p.extension() == ".obj" &&
        std::filesystem::exists(p.parent_path() / (p.stem().string() + ".pc2"))) {
      clips.push_back(p);
    }
  }
  std::sort(clips.begin(), clips.end());
  return clips;
}

}  // namespace

absl::Status SeedWithRealAnalyses(const std::string& gallopd_path, const std::string& db,
                                  const std::vector<std::string>& server_args,
                                  const std::optional<std::filesystem::path>& real_data) {
  std::vector<std::filesystem::path> clips;
  if (real_data) clips = RealClips(*real_data);
  testing::GallopdOptions options;
  options.db = db;
  options.args = server_args;
  // The server trains once, on every upload below, as the last one is stored.
  options.args.push_back(
      absl::StrCat("--min-train-animations=", testing::SmallLibrary().size() + clips.size()));
  options.args.push_back("--retrain-factor=0");
  std::string error;
  auto server = testing::GallopdProcess::Start(gallopd_path, options, &error);
  if (server == nullptr) return absl::UnavailableError("gallopd did not start: " + error);
  auto stub = server->NewStub();
  int64_t last = 0;
  for (const testing::SyntheticUpload& u : testing::SmallLibrary()) {
    v1::IngestResponse r;
    const grpc::Status s = testing::IngestFrames(*stub, u.name, {"library"}, u.frames, &r);
    if (!s.ok()) return Failed("ingest " + u.name, s);
    last = r.animation_id();
  }
  std::fprintf(stderr, "seed: %zu synthetic library animations stored\n",
               testing::SmallLibrary().size());
  for (const std::filesystem::path& clip : clips) {
    absl::StatusOr<DeformingMesh> mesh = ReadObjPc2(clip);
    if (!mesh.ok()) return mesh.status();
    absl::StatusOr<std::vector<std::string>> frames = EncodeDracoFrames(*mesh);
    if (!frames.ok()) return frames.status();
    v1::IngestResponse r;
    const grpc::Status s =
        testing::IngestFrames(*stub, clip.stem().string(), {"real"}, *frames, &r);
    if (!s.ok()) return Failed("ingest " + clip.string(), s);
    std::fprintf(stderr, "seed: %s stored\n", clip.filename().c_str());
    last = r.animation_id();
  }
  // A query answers once the model is trained and every upload labelled.
  v1::QueryResponse answer;
  if (const grpc::Status s = testing::QueryById(*stub, last, 1, &answer); !s.ok()) {
    return Failed("query after training", s);
  }
  std::fprintf(stderr, "seed: model version %lld trained\n",
               static_cast<long long>(answer.model_version()));
  stub.reset();
  if (const int code = server->Stop(); code != 0) {
    return absl::InternalError(absl::StrCat("gallopd exited with ", code, "\n", server->Log()));
  }
  return absl::OkStatus();
}

}  // namespace gallop::bench
