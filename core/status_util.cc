#include "core/status_util.h"

#include "absl/strings/cord.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"

namespace gallop {
namespace {

// Payload type URLs: one per kind of detail. Metadata and fields are lists of entries, each
// ended by '\n' (entries never hold one: keys, values and fields are identifiers and flag
// names, and the setters drop newlines).
constexpr char kReasonUrl[] = "gallop/reason";
constexpr char kMetadataUrl[] = "gallop/reason-metadata";
constexpr char kFieldsUrl[] = "gallop/fields";

std::string OneLine(absl::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (c == '\n') c = ' ';
  }
  return out;
}

absl::Status Append(absl::Status status, absl::string_view url, const std::string& entry) {
  if (status.ok()) return status;
  std::string list;
  if (const auto old = status.GetPayload(url)) list = std::string(*old);
  list += entry + "\n";
  status.SetPayload(url, absl::Cord(list));
  return status;
}

std::vector<std::string> Entries(const absl::Status& status, absl::string_view url) {
  std::vector<std::string> out;
  if (auto list = status.GetPayload(url)) {
    for (absl::string_view e : absl::StrSplit(std::string(*list), '\n', absl::SkipEmpty())) {
      out.emplace_back(e);
    }
  }
  return out;
}

}  // namespace

absl::Status Annotate(const absl::Status& status, absl::string_view context) {
  if (status.ok()) return status;
  absl::Status annotated(status.code(), absl::StrCat(context, ": ", status.message()));
  status.ForEachPayload([&annotated](absl::string_view url, const absl::Cord& payload) {
    annotated.SetPayload(url, payload);
  });
  return annotated;
}

absl::Status WithReason(absl::Status status, absl::string_view reason) {
  if (status.ok()) return status;
  status.SetPayload(kReasonUrl, absl::Cord(OneLine(reason)));
  return status;
}

absl::Status WithReasonMetadata(absl::Status status, absl::string_view key,
                                absl::string_view value) {
  return Append(std::move(status), kMetadataUrl, OneLine(key) + "=" + OneLine(value));
}

absl::Status WithField(absl::Status status, absl::string_view field) {
  return Append(std::move(status), kFieldsUrl, OneLine(field));
}

absl::Status WithLimit(absl::Status status, absl::string_view flag, int64_t limit) {
  status = WithReason(std::move(status), "LIMIT_EXCEEDED");
  status = WithReasonMetadata(std::move(status), "flag", flag);
  return WithReasonMetadata(std::move(status), "limit", absl::StrCat(limit));
}

std::optional<std::string> StatusReason(const absl::Status& status) {
  auto reason = status.GetPayload(kReasonUrl);
  if (!reason) return std::nullopt;
  return std::string(*reason);
}

std::vector<std::pair<std::string, std::string>> StatusReasonMetadata(const absl::Status& status) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& entry : Entries(status, kMetadataUrl)) {
    const size_t eq = entry.find('=');
    out.emplace_back(entry.substr(0, eq), eq == std::string::npos ? "" : entry.substr(eq + 1));
  }
  return out;
}

std::vector<std::string> StatusFields(const absl::Status& status) {
  return Entries(status, kFieldsUrl);
}

}  // namespace gallop
