#include "client/remote/ingest_command.h"

#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/command_status.h"
#include "client/remote/proto_json.h"
#include "gallop/v1/gallop.grpc.pb.h"

namespace gallop::client {
namespace {

// Per file: upload plus the server's analysis, which for a large animation takes a while.
constexpr double kIngestDeadlineSeconds = 600;

absl::StatusOr<v1::IngestResponse> IngestOne(v1::Motion::Stub& stub, const IngestFlags& flags,
                                             const UploadSource& source, const std::string& name,
                                             ProgressLine& progress, const std::string& label) {
  grpc::ClientContext context;
  SetDeadline(context, flags.remote, kIngestDeadlineSeconds);
  v1::IngestResponse response;
  std::unique_ptr<grpc::ClientWriter<v1::IngestRequest>> writer = stub.Ingest(&context, &response);
  v1::IngestRequest first;
  v1::AnimationHeader& header = *first.mutable_header();
  header = MakeUploadHeader(flags.upload);
  header.set_name(name);
  for (const std::string& tag : flags.tags) header.add_tags(tag);
  if (writer->Write(first) && WriteFrames(*writer, source.frames, progress, label)) {
    writer->WritesDone();
  }
  const grpc::Status status = writer->Finish();
  if (!status.ok()) {
    return FromGrpcStatus(status, flags.remote, absl::StrCat("ingest ", source.path));
  }
  return response;
}

double TotalMs(const google::protobuf::RepeatedPtrField<v1::StageTiming>& timings) {
  double ms = 0;
  for (const v1::StageTiming& t : timings) ms += DurationMs(t.elapsed());
  return ms;
}

std::string FormatResultLine(const UploadSource& source, const v1::IngestResponse& r) {
  const v1::AnalysisSummary& s = r.summary();
  const std::string state =
      r.already_existed() ? "already stored"
                          : absl::StrFormat("stored, analysed in %.0f ms", TotalMs(r.timings()));
  const std::string model = r.model_version() > 0 ? absl::StrCat("model v", r.model_version())
                                                  : std::string("not labelled yet (no model)");
  return absl::StrFormat(
      "id %d  %s: %d frames, %d vertices, %d triangles; %d key frames, %d temporal and %d "
      "spatio-temporal segments; %s; %s\n",
      r.animation_id(), source.path, s.frames(), s.vertices(), s.triangles(), s.key_frames(),
      s.temporal_segments(), s.spatiotemporal_segments(), state, model);
}

}  // namespace

CLI::App* AddIngestCommand(CLI::App& app, IngestFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "ingest", "Upload animations to gallopd, which analyses and stores them (prints their ids)");
  cmd->add_option("paths", flags.paths,
                  "Animations: folders of .obj, .ply or .drc frames, or .obj files with their "
                  ".pc2 or .mdd (one each)")
      ->required()
      ->type_name("PATH");
  cmd->add_option("--name", flags.name, "Display name (one PATH only; default: the file's stem)")
      ->type_name("NAME");
  cmd->add_option("--tag", flags.tags, "Tag for filtering queries and listings (repeatable)")
      ->type_name("TAG")
      ->allow_extra_args(false);
  cmd->add_flag("--json", flags.json,
                "Print one JSON document ({\"animations\": [...], \"failed\": [...]})");
  AddUploadFlags(cmd, flags.upload);
  AddRemoteFlags(cmd, flags.remote);
  return cmd;
}

absl::Status RunIngest(const IngestFlags& flags, std::ostream& out, std::ostream& err) {
  if (!flags.name.empty() && flags.paths.size() > 1) {
    return UsageError("ingest: --name needs exactly one PATH (each upload gets its own name)");
  }
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = OpenChannel(flags.remote);
  if (!channel.ok()) return channel.status();
  std::unique_ptr<v1::Motion::Stub> stub = v1::Motion::NewStub(*channel);

  ProgressLine progress(err, StderrIsInteractive(flags.upload.quiet));
  const bool notes = !flags.upload.quiet && !progress.interactive();
  const int total = static_cast<int>(flags.paths.size());
  nlohmann::ordered_json stored = nlohmann::ordered_json::array();
  nlohmann::ordered_json failed = nlohmann::ordered_json::array();
  std::vector<std::string> failed_paths;
  absl::Status first_error;
  int added = 0;
  int existing = 0;
  for (int i = 0; i < total; ++i) {
    const std::string& path = flags.paths[i];
    const std::string label = absl::StrFormat("[%d/%d] %s", i + 1, total, path);
    progress.Update(label, 0, "reading");
    absl::StatusOr<UploadSource> source = LoadUploadSource(path, flags.upload);
    absl::StatusOr<v1::IngestResponse> response;
    if (source.ok()) {
      if (notes) {
        progress.Note(absl::StrFormat("gallop: %s: uploading %d frames (%d bytes of Draco)", label,
                                      source->frames.size(), source->bytes));
      }
      const std::string name = flags.name.empty() ? source->name : flags.name;
      response = IngestOne(*stub, flags, *source, name, progress, label);
    } else {
      response = source.status();
    }
    if (!response.ok()) {
      // Nothing after this would get through either.
      if (absl::IsUnavailable(response.status())) return response.status();
      if (total > 1) progress.Note(absl::StrCat("gallop: error: ", response.status().message()));
      failed.push_back({{"path", path}, {"error", std::string(response.status().message())}});
      failed_paths.push_back(path);
      if (first_error.ok()) first_error = response.status();
      continue;
    }
    (response->already_existed() ? existing : added) += 1;
    if (flags.json) {
      stored.push_back({{"path", path},
                        {"id", response->animation_id()},
                        {"name", flags.name.empty() ? source->name : flags.name},
                        {"already_existed", response->already_existed()},
                        {"content_hash", response->content_hash()},
                        {"model_version", response->model_version()},
                        {"summary", SummaryToJson(response->summary())},
                        {"timings_ms", TimingsToJson(response->timings())}});
    } else {
      progress.Clear();
      out << FormatResultLine(*source, *response) << std::flush;
    }
  }
  progress.Clear();
  if (flags.json) {
    out << nlohmann::ordered_json{{"animations", std::move(stored)}, {"failed", std::move(failed)}}
               .dump(2)
        << "\n"
        << std::flush;
  }
  if (total > 1 && !flags.upload.quiet) {
    err << absl::StrFormat("gallop: ingested %d of %d files (%d new, %d already stored)\n",
                           added + existing, total, added, existing)
        << std::flush;
  }
  if (failed_paths.empty()) return absl::OkStatus();
  if (total == 1) return first_error;
  return absl::Status(first_error.code(),
                      absl::StrCat("ingest: ", failed_paths.size(), " of ", total,
                                   " files failed: ", absl::StrJoin(failed_paths, ", ")));
}

}  // namespace gallop::client
