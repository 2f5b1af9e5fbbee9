#include "client/remote/animation_commands.h"

#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/remote/progress.h"
#include "client/remote/proto_json.h"
#include "client/remote/table.h"
#include "core/io/file_util.h"
#include "core/status_util.h"
#include "gallop/v1/gallop.grpc.pb.h"
#include "proto/analysis_option_fields.h"

namespace gallop::client {
namespace {

// Metadata calls read one row or one page.
constexpr double kMetadataDeadlineSeconds = 30;
// Export streams every frame of an animation.
constexpr double kExportDeadlineSeconds = 600;

std::string FormatBytes(int64_t bytes) {
  if (bytes < 10 * 1024) return absl::StrCat(bytes, " B");
  if (bytes < 10 * 1024 * 1024) return absl::StrFormat("%.0f KB", bytes / 1024.0);
  return absl::StrFormat("%.1f MB", bytes / (1024.0 * 1024.0));
}

std::string JoinTags(const google::protobuf::RepeatedPtrField<std::string>& tags) {
  return tags.empty() ? "-" : absl::StrJoin(tags, ",");
}

// Key-frame graphs of real captures hold dozens of nodes; beyond these sizes a line lists the
// largest nodes only and leaves the edges to --json, so that a key frame stays two lines.
constexpr int kMaxNodesListed = 8;
constexpr int kMaxEdgesListed = 16;

// "0:D62 1:R844 ..." (index, D for deformed or R for rigid, triangles), the largest first when
// not every node is listed.
std::string FormatNodes(const v1::Graph& graph) {
  std::vector<int> order(graph.nodes_size());
  for (int n = 0; n < graph.nodes_size(); ++n) order[n] = n;
  const bool full = graph.nodes_size() <= kMaxNodesListed;
  if (!full) {
    std::stable_sort(order.begin(), order.end(), [&graph](int x, int y) {
      return graph.nodes(x).triangle_count() > graph.nodes(y).triangle_count();
    });
    order.resize(kMaxNodesListed);
  }
  std::vector<std::string> nodes;
  for (const int n : order) {
    const v1::GraphNode& node = graph.nodes(n);
    nodes.push_back(absl::StrCat(n, ":", node.kind() == v1::NODE_KIND_DEFORMED ? "D" : "R",
                                 node.triangle_count()));
  }
  return absl::StrCat(full ? "nodes " : "largest nodes ", absl::StrJoin(nodes, " "));
}

std::string FormatEdges(const v1::Graph& graph) {
  std::vector<std::string> edges;
  for (const v1::GraphEdge& e : graph.edges()) edges.push_back(absl::StrCat(e.u(), "-", e.v()));
  return absl::StrJoin(edges, " ");
}

void PrintShowText(const v1::Animation& a, const v1::Analysis& analysis, std::ostream& out) {
  const v1::AnalysisSummary& s = a.summary();
  out << absl::StrFormat("animation %d: %s\n", a.id(), a.name());
  out << absl::StrFormat("  tags          %s\n", JoinTags(a.tags()));
  out << absl::StrFormat("  frames        %d at %g fps (%.2f s)\n", s.frames(), a.frame_rate(),
                         s.frames() / a.frame_rate());
  out << absl::StrFormat("  mesh          %d vertices, %d triangles (%d degenerate)\n",
                         s.vertices(), s.triangles(), s.degenerate_triangles());
  out << absl::StrFormat("  stored        %s, %s of Draco frames\n",
                         FormatTimestamp(a.created_at()), FormatBytes(a.draco_bytes()));
  out << absl::StrFormat("  content hash  %s\n", a.content_hash());

  std::vector<std::string> options;
  for (const auto& [spec, field] : AnalysisOptionFields()) {
    options.push_back(absl::StrCat(
        spec->key, " ", FormatOptionValue(GetAnalysisOptionField(analysis.options(), field))));
  }
  out << "analysis (" << absl::StrJoin(options, ", ") << ")\n";
  out << absl::StrFormat("  temporal segments: %d (threshold %.4g)\n",
                         analysis.temporal_segments_size(), analysis.temporal_threshold());
  for (const v1::TemporalSegment& t : analysis.temporal_segments()) {
    out << absl::StrFormat("    frames %-9s Ds %.4g\n",
                           FormatFrameRange(t.frames().first(), t.frames().last()), t.ds());
  }
  // As `gallop analyze` does, segments with a footprint of a few triangles (noise, mostly) are
  // only counted; --json lists every one.
  const int tiny_limit = std::max(4, s.triangles() / 1000);
  int tiny = 0;
  for (const v1::SpatioTemporalSegment& st : analysis.spatiotemporal_segments()) {
    tiny += st.triangle_count() < tiny_limit ? 1 : 0;
  }
  out << absl::StrFormat(
      "  spatio-temporal segments: %d, %d tiny (footprint < %d triangles); %d deformed voxels, "
      "%d components of %d voxels dropped\n",
      analysis.spatiotemporal_segments_size(), tiny, tiny_limit, s.deformed_voxels(),
      s.dropped_components(), s.dropped_voxels());
  int index = 0;
  for (const v1::SpatioTemporalSegment& st : analysis.spatiotemporal_segments()) {
    if (st.triangle_count() >= tiny_limit) {
      out << absl::StrFormat("    #%-3d frames %-9s %6d triangles %8d voxels\n", index,
                             FormatFrameRange(st.frames().first(), st.frames().last()),
                             st.triangle_count(), st.deformed_voxels());
    }
    ++index;
  }
  out << absl::StrFormat(
      "  evolving graph: %d key frames (labels of model version %d; D deformed, R rigid, size "
      "in triangles)\n",
      analysis.key_frames_size(), analysis.model_version());
  index = 0;
  for (const v1::KeyFrame& k : analysis.key_frames()) {
    const v1::Graph& g = k.graph();
    int deformed = 0;
    for (const v1::GraphNode& n : g.nodes()) deformed += n.kind() == v1::NODE_KIND_DEFORMED;
    out << absl::StrFormat("    g%-3d frames %-9s label %-3s %d nodes (%d D, %d R), %d edges\n",
                           index++, FormatFrameRange(k.frames().first(), k.frames().last()),
                           k.label() < 0 ? "-" : absl::StrCat(k.label()), g.nodes_size(), deformed,
                           g.nodes_size() - deformed, g.edges_size());
    out << "          " << FormatNodes(g) << "\n";
    if (g.edges_size() > 0 && g.edges_size() <= kMaxEdgesListed) {
      out << "          edges " << FormatEdges(g) << "\n";
    }
  }
  if (!analysis.timings().empty()) {
    std::vector<std::string> stages;
    for (const v1::StageTiming& t : analysis.timings()) {
      stages.push_back(absl::StrFormat("%s %.1f ms", t.stage(), DurationMs(t.elapsed())));
    }
    out << "  timings: " << absl::StrJoin(stages, ", ") << "\n";
  }
}

absl::StatusOr<std::unique_ptr<v1::Motion::Stub>> Connect(const RemoteFlags& flags) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = OpenChannel(flags);
  if (!channel.ok()) return channel.status();
  return v1::Motion::NewStub(*channel);
}

}  // namespace

CLI::App* AddListCommand(CLI::App& app, ListFlags& flags) {
  CLI::App* cmd = app.add_subcommand("list", "List the animations stored in gallopd");
  cmd->add_option("--tag", flags.tags,
                  "Only animations carrying this tag (repeatable: all of them)")
      ->type_name("TAG")
      ->allow_extra_args(false);
  cmd->add_flag("--json", flags.json, "Print {\"animations\": [...], \"total_count\": N} as JSON");
  cmd->add_option("--view", flags.view,
                  "basic: four analysis counts of the summary read 0 (fast); full: every field, "
                  "as `gallop show` has it (reads each analysis)")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, v1::AnimationView>{{"basic", v1::ANIMATION_VIEW_BASIC},
                                                   {"full", v1::ANIMATION_VIEW_FULL}},
          CLI::ignore_case))
      ->type_name("basic|full")
      ->default_str("basic");
  AddRemoteFlags(cmd, flags.remote);
  return cmd;
}

CLI::App* AddUpdateCommand(CLI::App& app, UpdateFlags& flags) {
  CLI::App* cmd = app.add_subcommand("update", "Change the name or the tags of a stored animation");
  cmd->add_option("id", flags.id, "Animation id")
      ->required()
      ->check(CLI::PositiveNumber)
      ->type_name("ID");
  cmd->add_option("--name", flags.name, "New name (1 to 256 bytes)")->type_name("NAME");
  CLI::Option* tag = cmd->add_option("--tag", flags.tags,
                                     "New tag (repeatable; the tags given replace every stored "
                                     "one)")
                         ->type_name("TAG")
                         ->allow_extra_args(false);
  cmd->add_flag("--clear-tags", flags.clear_tags, "Remove every tag")->excludes(tag);
  cmd->add_flag("--json", flags.json, "Print the updated animation as JSON");
  AddRemoteFlags(cmd, flags.remote);
  return cmd;
}

CLI::App* AddShowCommand(CLI::App& app, ShowFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "show", "Show a stored animation: metadata, analysis summary, segments, evolving graph");
  cmd->add_option("id", flags.id, "Animation id")
      ->required()
      ->check(CLI::PositiveNumber)
      ->type_name("ID");
  cmd->add_flag("--json", flags.json, "Print {\"animation\": ..., \"analysis\": ...} as JSON");
  AddRemoteFlags(cmd, flags.remote);
  return cmd;
}

CLI::App* AddDeleteCommand(CLI::App& app, DeleteFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "delete", "Delete stored animations with their frames, analysis and labels");
  cmd->add_option("ids", flags.ids, "Animation ids")
      ->required()
      ->check(CLI::PositiveNumber)
      ->type_name("ID");
  AddRemoteFlags(cmd, flags.remote);
  return cmd;
}

CLI::App* AddExportCommand(CLI::App& app, ExportFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "export", "Write a stored animation's Draco frames to DIR/frame_0000.drc ...");
  cmd->add_option("id", flags.id, "Animation id")
      ->required()
      ->check(CLI::PositiveNumber)
      ->type_name("ID");
  cmd->add_option("dir", flags.dir, "Folder to write into (created if missing)")
      ->required()
      ->type_name("DIR");
  cmd->add_flag("-q,--quiet", flags.quiet, "No progress display on stderr");
  AddRemoteFlags(cmd, flags.remote);
  return cmd;
}

absl::Status RunList(const ListFlags& flags, std::ostream& out) {
  absl::StatusOr<std::unique_ptr<v1::Motion::Stub>> stub = Connect(flags.remote);
  if (!stub.ok()) return stub.status();
  std::vector<v1::Animation> animations;
  int64_t total = 0;
  v1::ListAnimationsRequest request;
  request.set_page_size(1000);
  request.set_view(flags.view);
  for (const std::string& tag : flags.tags) request.add_required_tags(tag);
  do {
    grpc::ClientContext context;
    SetDeadline(context, flags.remote, kMetadataDeadlineSeconds);
    v1::ListAnimationsResponse page;
    const grpc::Status status = (*stub)->ListAnimations(&context, request, &page);
    if (!status.ok()) return FromGrpcStatus(status, flags.remote, "list");
    for (v1::Animation& a : *page.mutable_animations()) animations.push_back(std::move(a));
    total = page.total_count();
    request.set_page_token(page.next_page_token());
  } while (!request.page_token().empty());

  if (flags.json) {
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const v1::Animation& a : animations) list.push_back(AnimationToJson(a));
    out << nlohmann::ordered_json{{"animations", std::move(list)}, {"total_count", total}}.dump(2)
        << "\n";
  } else {
    TextTable table({{"id", true},
                     {"name", false},
                     {"tags", false},
                     {"frames", true},
                     {"triangles", true},
                     {"key frames", true},
                     {"size", true},
                     {"created", false}});
    for (const v1::Animation& a : animations) {
      table.AddRow({absl::StrCat(a.id()), a.name(), JoinTags(a.tags()),
                    absl::StrCat(a.summary().frames()), absl::StrCat(a.summary().triangles()),
                    absl::StrCat(a.summary().key_frames()), FormatBytes(a.draco_bytes()),
                    FormatTimestamp(a.created_at())});
    }
    if (!animations.empty()) out << table.Format();
    if (flags.tags.empty()) {
      out << absl::StrFormat("%d animations stored\n", total);
    } else {
      out << absl::StrFormat("%d of %d stored animations carry %s\n", animations.size(), total,
                             absl::StrJoin(flags.tags, " and "));
    }
  }
  out.flush();
  return absl::OkStatus();
}

absl::Status RunShow(const ShowFlags& flags, std::ostream& out) {
  absl::StatusOr<std::unique_ptr<v1::Motion::Stub>> stub = Connect(flags.remote);
  if (!stub.ok()) return stub.status();
  const std::string what = absl::StrCat("show ", flags.id);
  v1::Animation animation;
  {
    grpc::ClientContext context;
    SetDeadline(context, flags.remote, kMetadataDeadlineSeconds);
    v1::GetAnimationRequest request;
    request.set_id(flags.id);
    const grpc::Status status = (*stub)->GetAnimation(&context, request, &animation);
    if (!status.ok()) return FromGrpcStatus(status, flags.remote, what);
  }
  v1::Analysis analysis;
  {
    grpc::ClientContext context;
    SetDeadline(context, flags.remote, kMetadataDeadlineSeconds);
    v1::GetAnalysisRequest request;
    request.set_id(flags.id);
    const grpc::Status status = (*stub)->GetAnalysis(&context, request, &analysis);
    if (!status.ok()) return FromGrpcStatus(status, flags.remote, what);
  }
  if (flags.json) {
    out << nlohmann::ordered_json{{"animation", AnimationToJson(animation)},
                                  {"analysis", AnalysisToJson(analysis)}}
               .dump(2)
        << "\n";
  } else {
    PrintShowText(animation, analysis, out);
  }
  out.flush();
  return absl::OkStatus();
}

absl::Status RunUpdate(const UpdateFlags& flags, std::ostream& out) {
  v1::UpdateAnimationRequest request;
  request.mutable_animation()->set_id(flags.id);
  if (flags.name.has_value()) {
    request.mutable_animation()->set_name(*flags.name);
    request.mutable_update_mask()->add_paths("name");
  }
  if (!flags.tags.empty() && flags.clear_tags) {
    return absl::InvalidArgumentError("update: --tag and --clear-tags exclude each other");
  }
  if (!flags.tags.empty() || flags.clear_tags) {
    for (const std::string& tag : flags.tags) request.mutable_animation()->add_tags(tag);
    request.mutable_update_mask()->add_paths("tags");
  }
  if (request.update_mask().paths().empty()) {
    return absl::InvalidArgumentError(
        "update: nothing to change; give --name, --tag or --clear-tags");
  }
  absl::StatusOr<std::unique_ptr<v1::Motion::Stub>> stub = Connect(flags.remote);
  if (!stub.ok()) return stub.status();
  grpc::ClientContext context;
  SetDeadline(context, flags.remote, kMetadataDeadlineSeconds);
  v1::Animation animation;
  const grpc::Status status = (*stub)->UpdateAnimation(&context, request, &animation);
  if (!status.ok()) {
    return FromGrpcStatus(status, flags.remote, absl::StrCat("update ", flags.id));
  }
  if (flags.json) {
    out << AnimationToJson(animation).dump(2) << "\n";
  } else {
    out << absl::StrFormat("animation %d: %s\n  tags          %s\n", animation.id(),
                           animation.name(), JoinTags(animation.tags()));
  }
  out.flush();
  return absl::OkStatus();
}

absl::Status RunDelete(const DeleteFlags& flags, std::ostream& out) {
  absl::StatusOr<std::unique_ptr<v1::Motion::Stub>> stub = Connect(flags.remote);
  if (!stub.ok()) return stub.status();
  for (const int64_t id : flags.ids) {
    grpc::ClientContext context;
    SetDeadline(context, flags.remote, kMetadataDeadlineSeconds);
    v1::DeleteAnimationRequest request;
    request.set_id(id);
    v1::DeleteAnimationResponse response;
    const grpc::Status status = (*stub)->DeleteAnimation(&context, request, &response);
    if (!status.ok()) return FromGrpcStatus(status, flags.remote, absl::StrCat("delete ", id));
    out << "deleted animation " << id << "\n" << std::flush;
  }
  return absl::OkStatus();
}

absl::Status RunExport(const ExportFlags& flags, std::ostream& out, std::ostream& err) {
  absl::StatusOr<std::unique_ptr<v1::Motion::Stub>> stub = Connect(flags.remote);
  if (!stub.ok()) return stub.status();
  const std::filesystem::path dir(flags.dir);
  // Stale frames beside the new ones would read back as one longer animation.
  if (absl::Status s = PrepareEmptyFrameFolder(dir, ".drc"); !s.ok()) {
    return Annotate(s, absl::StrCat("export ", flags.id));
  }

  grpc::ClientContext context;
  SetDeadline(context, flags.remote, kExportDeadlineSeconds);
  v1::ExportAnimationRequest request;
  request.set_id(flags.id);
  std::unique_ptr<grpc::ClientReader<v1::ExportAnimationResponse>> reader =
      (*stub)->ExportAnimation(&context, request);
  ProgressLine progress(err, StderrIsInteractive(flags.quiet));
  v1::ExportAnimationResponse message;
  v1::Animation animation;
  int frames = 0;
  int64_t bytes = 0;
  absl::Status write_error;
  while (reader->Read(&message)) {
    if (message.has_animation()) {
      animation = message.animation();
      continue;
    }
    const std::filesystem::path file = dir / absl::StrFormat("frame_%04d.drc", frames);
    write_error = WriteStringToFile(file, message.frame());
    if (!write_error.ok()) {
      // Ends the stream; Finish() then reports CANCELLED, which is not the story to tell.
      context.TryCancel();
      break;
    }
    bytes += static_cast<int64_t>(message.frame().size());
    ++frames;
    const int total = std::max(animation.summary().frames(), frames);
    progress.Update(absl::StrCat("export ", flags.id), static_cast<double>(frames) / total,
                    absl::StrCat(frames, "/", total, " frames"));
  }
  const grpc::Status status = reader->Finish();
  progress.Clear();
  if (!write_error.ok() || !status.ok()) {
    // A partial export would read back as a shorter animation.
    for (int p = 0; p < frames; ++p) {
      std::error_code ec;
      std::filesystem::remove(dir / absl::StrFormat("frame_%04d.drc", p), ec);
    }
  }
  if (!write_error.ok()) {
    return Annotate(write_error, absl::StrCat("export ", flags.id));
  }
  if (!status.ok()) {
    return FromGrpcStatus(status, flags.remote, absl::StrCat("export ", flags.id));
  }
  out << absl::StrFormat("exported animation %d (%s): %d frames, %s -> %s\n", flags.id,
                         animation.name(), frames, FormatBytes(bytes), dir.string())
      << std::flush;
  return absl::OkStatus();
}

}  // namespace gallop::client
