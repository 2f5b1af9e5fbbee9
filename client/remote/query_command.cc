#include "client/remote/query_command.h"

#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/command_status.h"
#include "client/remote/proto_json.h"
#include "client/remote/query_viewer.h"
#include "client/remote/table.h"
#include "gallop/v1/gallop.grpc.pb.h"

namespace gallop::client {
namespace {

// A stored target is a scan of in-memory label sequences; an upload is analysed first.
constexpr double kQueryByIdDeadlineSeconds = 120;
constexpr double kQueryUploadDeadlineSeconds = 600;

std::string SpanOrDash(bool has, const v1::FrameRange& range) {
  return has ? FormatFrameRange(range.first(), range.last()) : "-";
}

}  // namespace

CLI::App* AddQueryCommand(CLI::App& app, QueryFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "query", "Rank the stored animations by how much they move like PATH or stored animation ID");
  cmd->add_option("path", flags.path,
                  "Animation to search with (uploaded, not stored): a folder of .obj, .ply or "
                  ".drc frames, or an .obj with its .pc2 or .mdd")
      ->type_name("PATH");
  cmd->add_option("--id", flags.id, "Search with this stored animation instead of PATH")
      ->check(CLI::PositiveNumber)
      ->type_name("ID");
  cmd->add_option("-k,--top-k", flags.top_k, "Results wanted")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option_function<double>(
         "--min-rho", [&flags](const double& v) { flags.min_rho = v; },
         "Only results with rho >= R (Smith-Waterman)")
      ->check(CLI::Range(0.0, 1.0))
      ->type_name("R");
  cmd->add_option("--tag", flags.tags,
                  "Only animations carrying this tag (repeatable: all of them)")
      ->type_name("TAG")
      ->allow_extra_args(false);
  const std::map<std::string, v1::Aligner> aligners = {
      {"sw", v1::ALIGNER_SMITH_WATERMAN}, {"dtw", v1::ALIGNER_DTW}, {"mdtw", v1::ALIGNER_MDTW}};
  cmd->add_option("--aligner", flags.aligner,
                  "sw: Smith-Waterman on the key-frame labels (rho); dtw/mdtw: time warping of "
                  "the graph distances (small corpora)")
      ->transform(CLI::CheckedTransformer(aligners, CLI::ignore_case))
      ->default_str("sw");
  cmd->add_flag("--exclude-self", flags.exclude_self, "With --id: leave ID out of the results");
  cmd->add_flag("--json", flags.json, "Print {\"results\": [...]} as JSON, best first");
  cmd->add_option("--html-out", flags.html_out,
                  "Also write a page showing the query and its best matches as meshes playing "
                  "in sync (DIR/index.html; fetches their frames; opens from the folder)")
      ->type_name("DIR");
  AddUploadFlags(cmd, flags.upload);
  AddRemoteFlags(cmd, flags.remote);
  return cmd;
}

std::string FormatQueryTable(const v1::QueryResponse& response) {
  const bool sw = response.aligner() != v1::ALIGNER_DTW && response.aligner() != v1::ALIGNER_MDTW;
  // A server whose method weighs in histograms ranks by score: show it and the affinity.
  const bool fused =
      sw && std::any_of(response.results().begin(), response.results().end(),
                        [](const v1::QueryResult& r) { return r.has_histogram_affinity(); });
  std::vector<TableColumn> columns = {
      {"rank", true}, {"id", true}, {"name", false}, {sw ? "rho" : "distance", true}};
  if (fused) {
    columns.push_back({"score", true});
    columns.push_back({"histogram", true});
  }
  const bool significance =
      sw && std::any_of(response.results().begin(), response.results().end(),
                        [](const v1::QueryResult& r) { return r.has_e_value(); });
  if (significance) columns.push_back({"E-value", true});
  for (const TableColumn& c : {TableColumn{"query frames", false},
                               TableColumn{"matched frames", false}, TableColumn{"pairs", true}}) {
    columns.push_back(c);
  }
  TextTable table(columns);
  int rank = 0;
  for (const v1::QueryResult& r : response.results()) {
    std::vector<std::string> row = {
        absl::StrCat(++rank), absl::StrCat(r.animation_id()), r.name(),
        sw ? absl::StrFormat("%.3f", r.rho()) : absl::StrFormat("%.4g", r.distance())};
    if (fused) {
      row.push_back(absl::StrFormat("%.3f", r.score()));
      row.push_back(absl::StrFormat("%.3f", r.histogram_affinity()));
    }
    if (significance) row.push_back(r.has_e_value() ? absl::StrFormat("%.2g", r.e_value()) : "-");
    row.push_back(SpanOrDash(r.has_query_span(), r.query_span()));
    row.push_back(SpanOrDash(r.has_target_span(), r.target_span()));
    row.push_back(absl::StrCat(r.matches_size()));
    table.AddRow(row);
  }
  return table.Format();
}

absl::Status RunQuery(const QueryFlags& flags, std::ostream& out, std::ostream& err) {
  if (flags.path.empty() == (flags.id == 0)) {
    return UsageError("query: give exactly one of PATH and --id ID");
  }
  if (flags.exclude_self && flags.id == 0) return UsageError("query: --exclude-self needs --id");
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = OpenChannel(flags.remote);
  if (!channel.ok()) return channel.status();
  std::unique_ptr<v1::Motion::Stub> stub = v1::Motion::NewStub(*channel);

  std::optional<UploadSource> source;
  if (!flags.path.empty()) {
    absl::StatusOr<UploadSource> loaded = LoadUploadSource(flags.path, flags.upload);
    if (!loaded.ok()) return loaded.status();
    source = *std::move(loaded);
  }

  v1::QueryRequest first;
  v1::QueryHeader& header = *first.mutable_header();
  if (source) {
    *header.mutable_upload() = MakeUploadHeader(flags.upload);
  } else {
    header.set_animation_id(flags.id);
  }
  header.set_top_k(flags.top_k);
  if (flags.min_rho) header.set_min_rho(*flags.min_rho);
  for (const std::string& tag : flags.tags) header.add_required_tags(tag);
  header.set_aligner(flags.aligner);
  header.set_exclude_target(flags.exclude_self);

  grpc::ClientContext context;
  SetDeadline(context, flags.remote,
              source ? kQueryUploadDeadlineSeconds : kQueryByIdDeadlineSeconds);
  v1::QueryResponse response;
  {
    ProgressLine progress(err, StderrIsInteractive(flags.upload.quiet));
    std::unique_ptr<grpc::ClientWriter<v1::QueryRequest>> writer = stub->Query(&context, &response);
    bool ok = writer->Write(first);
    if (ok && source) ok = WriteFrames(*writer, source->frames, progress, flags.path);
    if (ok) writer->WritesDone();
    const grpc::Status status = writer->Finish();
    if (!status.ok()) {
      return FromGrpcStatus(
          status, flags.remote,
          source ? absl::StrCat("query ", flags.path) : absl::StrCat("query --id ", flags.id));
    }
  }

  if (!flags.html_out.empty()) {
    if (absl::Status s = WriteQueryViewer(flags.html_out, *stub, flags.remote, response, flags.id,
                                          source ? &*source : nullptr);
        !s.ok()) {
      return s;
    }
  }
  if (flags.json) {
    nlohmann::ordered_json results = nlohmann::ordered_json::array();
    for (const v1::QueryResult& r : response.results()) results.push_back(QueryResultToJson(r));
    nlohmann::ordered_json query =
        source ? nlohmann::ordered_json{{"path", flags.path},
                                        {"summary", SummaryToJson(response.target_summary())}}
               : nlohmann::ordered_json{{"id", flags.id}};
    out << nlohmann::ordered_json{{"query", std::move(query)},
                                  {"model_version", response.model_version()},
                                  {"candidates", response.candidates()},
                                  {"aligner", ProtoAlignerName(response.aligner())},
                                  {"results", std::move(results)}}
               .dump(2)
        << "\n";
  } else {
    const std::string target = source ? absl::StrFormat("%s (%d frames, %d key frames)", flags.path,
                                                        response.target_summary().frames(),
                                                        response.target_summary().key_frames())
                                      : absl::StrCat("animation ", flags.id);
    const std::string aligner = flags.aligner == v1::ALIGNER_DTW    ? "DTW"
                                : flags.aligner == v1::ALIGNER_MDTW ? "mDTW"
                                                                    : "Smith-Waterman";
    out << absl::StrFormat("query %s: %d of %d candidates, %s, model version %d\n", target,
                           response.results_size(), response.candidates(), aligner,
                           response.model_version());
    out << FormatQueryTable(response);
  }
  out.flush();
  return absl::OkStatus();
}

}  // namespace gallop::client
