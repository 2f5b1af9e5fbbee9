// Every entry of the option table survives each way an option travels: the analysis flags,
// --method-option, the JSON report of `gallop analyze`, the proto of the server and the options
// JSON the server stores. A new entry is covered without touching this file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>
#include <vector>

#include "client/analysis_flags.h"
#include "client/analysis_report.h"
#include "core/method.h"
#include "core/option_table.h"
#include "core/status_macros.h"
#include "proto/analysis_option_fields.h"
#include "server/proto_convert.h"
#include "tests/cli_parse.h"
#include "tests/option_values.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

// The analysis options after parsing `args` (after the program and subcommand names).
absl::StatusOr<AnalysisOptions> ParseFlags(std::vector<std::string> args) {
  CLI::App app;
  CLI::App* cmd = app.add_subcommand("analyze");
  const client::AnalysisFlagSet flags = client::AddAnalysisFlags(cmd, AnalysisOptions());
  args.insert(args.begin(), {"gallop", "analyze"});
  GALLOP_RETURN_IF_ERROR(testing::ParseCommandLine(app, args));
  AnalysisOptions options;
  flags.ApplyGiven(&options);
  return options;
}

// The command line that sets `spec` to `value`.
std::vector<std::string> FlagArgs(const OptionSpec& spec, const OptionValue& value) {
  if (spec.type == OptionType::kBool) {
    return {std::get<bool>(value) ? "--" + spec.flag : "--no-" + spec.flag};
  }
  return {"--" + spec.flag, FormatOptionValue(value)};
}

OptionValue Get(const OptionSpec& spec, const AnalysisOptions& analysis) {
  MethodOptions m;
  m.analysis = analysis;
  return spec.get(m);
}

bool IsAnalysisOption(const OptionSpec& spec) {
  return spec.group == OptionGroup::kAnalysis || spec.group == OptionGroup::kHistograms;
}

bool HasProtoField(const OptionSpec& spec) { return FindAnalysisOptionField(spec.key) != nullptr; }

TEST(OptionRoundTripTest, EveryOptionSurvivesFlagsProtoAndJson) {
  int flags = 0, proto = 0;
  for (const OptionSpec& spec : OptionTable()) {
    SCOPED_TRACE(spec.key);
    const OptionValue value = testing::NonDefaultValue(spec, spec.get(MethodOptions()));
    MethodOptions method;
    // --method-option, and through it DescribeMethod.
    if (spec.method_key) {
      ASSERT_THAT(SetMethodOption(spec.key, FormatOptionValue(value), &method), IsOk());
      if (spec.described_unless != FormatOptionValue(value)) {
        EXPECT_THAT(DescribeMethod(method),
                    HasSubstr(absl::StrCat(spec.key, "=", FormatOptionValue(value))));
      }
    } else {
      ASSERT_EQ(spec.set(value, &method), "");
    }
    ASSERT_EQ(spec.get(method), value);
    // The analysis flags.
    if (!spec.flag.empty()) {
      ++flags;
      const absl::StatusOr<AnalysisOptions> parsed = ParseFlags(FlagArgs(spec, value));
      ASSERT_THAT(parsed, IsOk());
      EXPECT_EQ(Get(spec, *parsed), value);
      EXPECT_EQ(*parsed, method.analysis);
    }
    if (!IsAnalysisOption(spec)) continue;
    // The JSON report of `gallop analyze`.
    Analysis analysis;
    analysis.options = method.analysis;
    const nlohmann::ordered_json report = client::AnalysisToJson(analysis, {});
    ASSERT_TRUE(report["options"].contains(spec.key));
    std::visit([&](const auto& v) { EXPECT_EQ(report["options"][spec.key], v); }, value);
    if (!HasProtoField(spec)) continue;
    // Options -> proto -> options, and the stored JSON -> proto -> options.
    ++proto;
    v1::AnalysisOptions message;
    server::AnalysisOptionsToProto(method.analysis, &message);
    const absl::StatusOr<AnalysisOptions> back = server::AnalysisOptionsFromProto(message);
    ASSERT_THAT(back, IsOk());
    EXPECT_EQ(Get(spec, *back), value);
    const std::string stored = server::AnalysisOptionsToJson(method.analysis, method);
    v1::AnalysisOptions echoed;
    ASSERT_THAT(server::AnalysisOptionsJsonToProto(stored, 1, &echoed), IsOk());
    const absl::StatusOr<AnalysisOptions> restored = server::AnalysisOptionsFromProto(echoed);
    ASSERT_THAT(restored, IsOk());
    EXPECT_EQ(Get(spec, *restored), value);
  }
  EXPECT_GE(flags, 24);
  // Every option field of the proto is an entry of the table.
  EXPECT_EQ(proto, v1::AnalysisOptions::descriptor()->field_count());
}

TEST(OptionRoundTripTest, TheAnalysisFlagsKeepTheirNames) {
  CLI::App app;
  CLI::App* cmd = app.add_subcommand("analyze");
  client::AddAnalysisFlags(cmd, AnalysisOptions());
  for (const char* flag : {"--theta1",
                           "--theta2",
                           "--tau-s",
                           "--min-segment-voxels",
                           "--fill-holes-fraction",
                           "--min-segment-fraction",
                           "--min-segment-seconds",
                           "--previous-lag-seconds",
                           "--hysteresis-ratio",
                           "--temporal-first",
                           "--no-temporal-first",
                           "--min-key-frame-fraction",
                           "--local-footprints",
                           "--no-local-footprints",
                           "--hole-fraction",
                           "--merge-isomorphic-key-frames",
                           "--no-merge-isomorphic-key-frames",
                           "--min-footprint-fraction",
                           "--surface-smoothing",
                           "--auto-smoothing-noise",
                           "--noise-floor",
                           "--noise-sigma-factor",
                           "--temporal-smoothing",
                           "--rest-frame",
                           "--frame-rate",
                           "--normalization",
                           "--degenerate-ratio"}) {
    EXPECT_NE(cmd->get_option_no_throw(flag), nullptr) << flag;
  }
}

TEST(OptionRoundTripTest, AnOutOfRangeValueIsRefusedNamingTheKeyEverywhere) {
  for (const OptionSpec& spec : OptionTable()) {
    const std::optional<OptionValue> outside = testing::OutOfRangeValue(spec);
    if (!outside) continue;
    SCOPED_TRACE(spec.key);
    const std::string text = FormatOptionValue(*outside);
    if (!spec.flag.empty()) {
      const absl::StatusOr<AnalysisOptions> parsed = ParseFlags({"--" + spec.flag + "=" + text});
      EXPECT_THAT(parsed, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(spec.key)));
    }
    MethodOptions method;
    ASSERT_EQ(spec.set(*outside, &method), "");
    method.analysis.compute_histograms = true;
    switch (spec.group) {
      case OptionGroup::kAnalysis:
      case OptionGroup::kHistograms:
        EXPECT_THAT(ValidateAnalysisOptions(method.analysis, 1000),
                    StatusIs(absl::StatusCode::kOutOfRange, HasSubstr(spec.key)));
        break;
      case OptionGroup::kModel:
        EXPECT_THAT(MotionModel::Train(std::vector<Graph>{Graph()}, method.model),
                    StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(spec.key)));
        break;
      case OptionGroup::kScore:
        EXPECT_THAT(ValidateMethodScore(method),
                    StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(spec.key)));
        break;
    }
    if (HasProtoField(spec)) {
      v1::AnalysisOptions message;
      SetAnalysisOptionField(*outside, FindAnalysisOptionField(spec.key)->field, &message);
      EXPECT_THAT(server::AnalysisOptionsFromProto(message),
                  StatusIs(absl::StatusCode::kInvalidArgument,
                           HasSubstr(absl::StrCat("options.", spec.key, " is ", text))));
    }
  }
}

}  // namespace
}  // namespace gallop
