#include "client/remote/remote_compare.h"

#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/command_status.h"
#include "client/compare_command.h"
#include "client/remote/proto_json.h"
#include "client/remote/table.h"
#include "gallop/v1/gallop.grpc.pb.h"

namespace gallop::client {
namespace {

// DTW reads both animations' graphs; still one request.
constexpr double kCompareDeadlineSeconds = 120;

v1::Aligner ToProto(Aligner aligner) {
  switch (aligner) {
    case Aligner::kDtw:
      return v1::ALIGNER_DTW;
    case Aligner::kMdtw:
      return v1::ALIGNER_MDTW;
    case Aligner::kSmithWaterman:
      break;
  }
  return v1::ALIGNER_SMITH_WATERMAN;
}

}  // namespace

void AddRemoteCompareFlags(CLI::App* compare_cmd, RemoteCompareFlags& flags) {
  AddRemoteFlags(compare_cmd, flags.remote);
  compare_cmd->footer(
      "With --server, or when A and B are both ids of stored animations (and not files), the "
      "server compares them (Smith-Waterman under its model, or DTW/mDTW with --aligner).");
}

std::optional<int64_t> ParseRemoteId(const std::string& text) {
  int64_t id = 0;
  if (text.empty() || !absl::ascii_isdigit(static_cast<unsigned char>(text[0]))) {
    return std::nullopt;
  }
  if (!absl::SimpleAtoi(text, &id) || id <= 0) return std::nullopt;
  std::error_code ec;
  if (std::filesystem::exists(text, ec)) return std::nullopt;
  return id;
}

absl::StatusOr<bool> ResolveRemoteCompare(const CompareFlags& offline, RemoteCompareFlags& flags) {
  const std::optional<int64_t> a = ParseRemoteId(offline.a);
  const std::optional<int64_t> b = ParseRemoteId(offline.b);
  const bool remote = !flags.remote.server.empty() || (a.has_value() && b.has_value());
  if (!remote) return false;
  if (!a.has_value() || !b.has_value()) {
    return UsageError(absl::StrCat("compare --server: '", a ? offline.b : offline.a,
                                   "' is not the id of a stored animation (files are compared "
                                   "offline, without --server)"));
  }
  if (!offline.model.empty() || !offline.png_out.empty() || offline.method.method != "default" ||
      !offline.method.method_options.empty()) {
    return UsageError(
        "compare: --model, --png-out, --method and --method-option are for comparing files "
        "offline; the server compares stored animations with its own analysis and model");
  }
  flags.first_id = *a;
  flags.second_id = *b;
  flags.aligner = ToProto(offline.aligner);
  flags.json = offline.json;
  return true;
}

absl::Status RunCompareOfflineOrRemote(const CompareFlags& offline, RemoteCompareFlags& flags,
                                       std::ostream& out, std::ostream& log) {
  absl::StatusOr<bool> remote = ResolveRemoteCompare(offline, flags);
  if (!remote.ok()) return remote.status();
  return *remote ? RunRemoteCompare(flags, out) : RunCompare(offline, out, log);
}

absl::Status RunRemoteCompare(const RemoteCompareFlags& flags, std::ostream& out) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = OpenChannel(flags.remote);
  if (!channel.ok()) return channel.status();
  std::unique_ptr<v1::Motion::Stub> stub = v1::Motion::NewStub(*channel);
  grpc::ClientContext context;
  SetDeadline(context, flags.remote, kCompareDeadlineSeconds);
  v1::CompareRequest request;
  request.set_first_id(flags.first_id);
  request.set_second_id(flags.second_id);
  request.set_aligner(flags.aligner);
  v1::CompareResponse response;
  const grpc::Status status = stub->Compare(&context, request, &response);
  if (!status.ok()) {
    return FromGrpcStatus(status, flags.remote,
                          absl::StrCat("compare ", flags.first_id, " ", flags.second_id));
  }

  const bool sw = response.aligner() != v1::ALIGNER_DTW && response.aligner() != v1::ALIGNER_MDTW;
  if (flags.json) {
    nlohmann::ordered_json matched = nlohmann::ordered_json::array();
    for (const v1::MatchedRange& m : response.matches()) {
      matched.push_back({{"a", FrameRangeToJson(m.query())},
                         {"b", FrameRangeToJson(m.target())},
                         {"a_key_frame", m.query_key_frame()},
                         {"b_key_frame", m.target_key_frame()}});
    }
    nlohmann::ordered_json j = {{"a", flags.first_id},
                                {"b", flags.second_id},
                                {"mode", "server"},
                                {"aligner", ProtoAlignerName(response.aligner())},
                                {"model_version", response.model_version()},
                                {"rho", response.rho()},
                                {"delta_ab", response.delta_ab()},
                                {"delta_aa", response.delta_aa()},
                                {"delta_bb", response.delta_bb()}};
    if (sw) j["score"] = response.score();
    if (response.has_histogram_affinity()) j["histogram_affinity"] = response.histogram_affinity();
    if (!sw) j["dtw_distance"] = response.distance();
    j["matched_frames"] = std::move(matched);
    out << j.dump(2) << "\n";
  } else {
    if (sw) {
      out << absl::StrFormat(
          "animations %d and %d (Smith-Waterman, model version %d): rho = %.4f  (delta_ab %.4f, "
          "delta_aa %.4f, delta_bb %.4f)\n",
          flags.first_id, flags.second_id, response.model_version(), response.rho(),
          response.delta_ab(), response.delta_aa(), response.delta_bb());
      if (response.has_histogram_affinity()) {
        out << absl::StrFormat("score = %.4f  (histogram affinity %.4f)\n", response.score(),
                               response.histogram_affinity());
      }
    } else {
      out << absl::StrFormat("animations %d and %d (%s): distance = %.4f per step of the path\n",
                             flags.first_id, flags.second_id,
                             response.aligner() == v1::ALIGNER_DTW ? "DTW" : "mDTW",
                             response.distance());
    }
    if (response.matches().empty()) {
      out << "no key frames aligned\n";
    } else {
      TextTable table({{"key frames", false},
                       {absl::StrCat("frames of ", flags.first_id), false},
                       {absl::StrCat("frames of ", flags.second_id), false}});
      for (const v1::MatchedRange& m : response.matches()) {
        table.AddRow({absl::StrCat(m.query_key_frame(), " ~ ", m.target_key_frame()),
                      FormatFrameRange(m.query().first(), m.query().last()),
                      FormatFrameRange(m.target().first(), m.target().last())});
      }
      out << table.Format();
    }
  }
  out.flush();
  return absl::OkStatus();
}

}  // namespace gallop::client
