#include "client/remote/remote_compare.h"

#include <grpcpp/grpcpp.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/remote/proto_json.h"
#include "client/remote/table.h"
#include "gallop/v1/gallop.grpc.pb.h"

namespace gallop::client {
namespace {

// DTW reads both animations' graphs; still one request.
constexpr double kCompareDeadlineSeconds = 120;

}  // namespace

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

std::optional<v1::Aligner> ParseAligner(const std::string& name) {
  const std::string lower = absl::AsciiStrToLower(name);
  if (lower.empty() || lower == "sw") return v1::ALIGNER_SMITH_WATERMAN;
  if (lower == "dtw") return v1::ALIGNER_DTW;
  if (lower == "mdtw") return v1::ALIGNER_MDTW;
  return std::nullopt;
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
    nlohmann::json matched = nlohmann::json::array();
    for (const v1::MatchedRange& m : response.matches()) matched.push_back(MatchedRangeToJson(m));
    out << nlohmann::json{{"first_id", flags.first_id},
                          {"second_id", flags.second_id},
                          {"aligner", AlignerName(response.aligner())},
                          {"rho", response.rho()},
                          {"delta_ab", response.delta_ab()},
                          {"delta_aa", response.delta_aa()},
                          {"delta_bb", response.delta_bb()},
                          {"distance", response.distance()},
                          {"model_version", response.model_version()},
                          {"matched_frames", std::move(matched)}}
               .dump(2)
        << "\n";
  } else {
    if (sw) {
      out << absl::StrFormat(
          "animations %d and %d (Smith-Waterman, model version %d): rho %.4f (delta_ab %.4g, "
          "delta_aa %.4g, delta_bb %.4g)\n",
          flags.first_id, flags.second_id, response.model_version(), response.rho(),
          response.delta_ab(), response.delta_aa(), response.delta_bb());
    } else {
      out << absl::StrFormat(
          "animations %d and %d (%s): distance %.4g\n", flags.first_id, flags.second_id,
          response.aligner() == v1::ALIGNER_DTW ? "DTW" : "mDTW", response.distance());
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
