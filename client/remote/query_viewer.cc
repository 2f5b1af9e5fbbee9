#include "client/remote/query_viewer.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <memory>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/io/draco_frames.h"
#include "core/status_macros.h"

namespace gallop::client {
namespace {

// As `gallop show` and `gallop export`.
constexpr double kAnalysisDeadlineSeconds = 30;
constexpr double kExportDeadlineSeconds = 600;

struct FetchedAnimation {
  std::string name;
  std::optional<DeformingMesh> mesh;
  std::vector<ViewerKeyFrame> key_frames;
};

absl::StatusOr<DeformingMesh> ExportMesh(v1::Motion::Stub& stub, const RemoteFlags& remote,
                                         int64_t id, const std::string& name) {
  grpc::ClientContext context;
  SetDeadline(context, remote, kExportDeadlineSeconds);
  v1::ExportAnimationRequest request;
  request.set_id(id);
  std::unique_ptr<grpc::ClientReader<v1::ExportAnimationResponse>> reader =
      stub.ExportAnimation(&context, request);
  v1::ExportAnimationResponse message;
  std::vector<std::string> frames;
  while (reader->Read(&message)) {
    if (message.has_frame()) frames.push_back(std::move(*message.mutable_frame()));
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) return FromGrpcStatus(status, remote, absl::StrCat("export ", id));
  return DecodeDracoFrames(frames, name);
}

absl::StatusOr<FetchedAnimation> Fetch(v1::Motion::Stub& stub, const RemoteFlags& remote,
                                       int64_t id, const std::string& name) {
  FetchedAnimation out;
  out.name = name.empty() ? absl::StrCat("animation ", id) : absl::StrCat(name, " (id ", id, ")");
  GALLOP_ASSIGN_OR_RETURN(DeformingMesh mesh, ExportMesh(stub, remote, id, out.name));
  v1::Analysis analysis;
  grpc::ClientContext context;
  SetDeadline(context, remote, kAnalysisDeadlineSeconds);
  v1::GetAnalysisRequest request;
  request.set_id(id);
  request.set_include_node_of_triangle(true);
  const grpc::Status status = stub.GetAnalysis(&context, request, &analysis);
  if (!status.ok()) return FromGrpcStatus(status, remote, absl::StrCat("analysis of ", id));
  GALLOP_ASSIGN_OR_RETURN(
      out.key_frames,
      ViewerKeyFramesFromProto(analysis, out.name, mesh.num_frames(), mesh.num_triangles()));
  out.mesh = std::move(mesh);
  return out;
}

}  // namespace

absl::StatusOr<std::vector<ViewerKeyFrame>> ViewerKeyFramesFromProto(const v1::Analysis& analysis,
                                                                     const std::string& name,
                                                                     int frames, int triangles) {
  std::vector<KeyFrame> key_frames;
  key_frames.reserve(static_cast<size_t>(analysis.key_frames_size()));
  for (int k = 0; k < analysis.key_frames_size(); ++k) {
    const v1::KeyFrame& p = analysis.key_frames(k);
    if (p.frames().first() < 0 || p.frames().first() > p.frames().last() ||
        p.frames().last() >= frames || p.node_of_triangle_size() != triangles) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: key frame %d (frames %d-%d, %d triangles) does not fit the exported %d frames "
          "of %d triangles",
          name, k, p.frames().first(), p.frames().last(), p.node_of_triangle_size(), frames,
          triangles));
    }
    KeyFrame kf;
    kf.first_frame = p.frames().first();
    kf.last_frame = p.frames().last();
    kf.active_segments.assign(p.active_segments().begin(), p.active_segments().end());
    for (const v1::GraphNode& node : p.graph().nodes()) {
      kf.graph.kinds.push_back(node.kind() == v1::NODE_KIND_DEFORMED ? NodeKind::kDeformed
                                                                     : NodeKind::kRigid);
      kf.graph.sizes.push_back(node.triangle_count());
    }
    // Nodes out of range are drawn grey by KeyFrameFaceColors.
    kf.node_of_triangle.assign(p.node_of_triangle().begin(), p.node_of_triangle().end());
    key_frames.push_back(std::move(kf));
  }
  return ViewerKeyFrames(key_frames);
}

absl::Status WriteQueryViewer(const std::filesystem::path& dir, v1::Motion::Stub& stub,
                              const RemoteFlags& remote, const v1::QueryResponse& response,
                              int64_t query_id, const UploadSource* upload) {
  FetchedAnimation query;
  if (upload != nullptr) {
    query.name = upload->path;
    GALLOP_ASSIGN_OR_RETURN(DeformingMesh mesh, DecodeDracoFrames(upload->frames, upload->path));
    query.mesh = std::move(mesh);
  } else {
    GALLOP_ASSIGN_OR_RETURN(query, Fetch(stub, remote, query_id, ""));
  }
  const int shown = std::min(response.results_size(), kMaxMatchPanels);
  std::vector<FetchedAnimation> fetched;
  fetched.reserve(static_cast<size_t>(shown));
  MatchViewerPage page;
  page.title = absl::StrCat("gallop query: ", query.name);
  page.query = {query.name, &*query.mesh, query.key_frames};
  for (int i = 0; i < shown; ++i) {
    const v1::QueryResult& r = response.results(i);
    GALLOP_ASSIGN_OR_RETURN(FetchedAnimation a, Fetch(stub, remote, r.animation_id(), r.name()));
    fetched.push_back(std::move(a));
    ViewerMatch m;
    m.rank = i + 1;
    m.score = r.score();
    m.rho = r.rho();
    if (r.has_e_value()) m.e_value = r.e_value();
    if (r.has_histogram_affinity()) m.histogram_affinity = r.histogram_affinity();
    if (response.aligner() == v1::ALIGNER_DTW || response.aligner() == v1::ALIGNER_MDTW) {
      m.distance = r.distance();
    }
    // Pairs stepping by (1, 1) in key frames merge into one block, as MatchedFrameRanges does
    // offline.
    for (int p = 0; p < r.matches_size(); ++p) {
      const v1::MatchedRange& range = r.matches(p);
      const FrameRange q{range.query().first(), range.query().last()};
      const FrameRange t{range.target().first(), range.target().last()};
      const bool continues = p > 0 &&
                             r.matches(p - 1).query_key_frame() + 1 == range.query_key_frame() &&
                             r.matches(p - 1).target_key_frame() + 1 == range.target_key_frame();
      if (continues) {
        m.matched_frames.back().first.last = q.last;
        m.matched_frames.back().second.last = t.last;
      } else {
        m.matched_frames.emplace_back(q, t);
      }
    }
    m.animation = {fetched.back().name, &*fetched.back().mesh, fetched.back().key_frames};
    page.matches.push_back(std::move(m));
  }
  return WriteMatchViewer(dir, page);
}

}  // namespace gallop::client
