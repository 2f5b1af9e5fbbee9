#include "core/option_table.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <optional>
#include <set>
#include <string>

#include "core/method.h"
#include "tests/option_values.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

// Converts to any member type, so that T{Any{}, ...} tells how many members an aggregate has.
struct Any {
  template <typename T>
  operator T() const;  // NOLINT: implicit on purpose; never defined (unevaluated only)
};

template <typename T, typename... A>
constexpr size_t MemberCount(A... a) {
  if constexpr (requires { T{a..., Any{}}; }) {
    return MemberCount<T>(a..., Any{});
  } else {
    return sizeof...(A);
  }
}

// Entries whose member is directly in the struct at `prefix` (no further dot).
size_t EntriesUnder(const std::string& prefix) {
  size_t n = 0;
  for (const OptionSpec& spec : OptionTable()) {
    const std::string& f = spec.field;
    if (f.rfind(prefix, 0) == 0 && f.find('.', prefix.size()) == std::string::npos) ++n;
  }
  return n;
}

// A member added to an options struct without an entry in the option table fails here: each
// struct has one entry per member, besides its nested option structs and the members named.
TEST(OptionTableTest, EveryMemberOfTheOptionStructsHasAnEntry) {
  // AnalysisOptions: strain, temporal, spatiotemporal, graph, histograms are structs.
  EXPECT_EQ(MemberCount<AnalysisOptions>(), EntriesUnder("analysis.") + 5);
  // StrainOptions::reference is ignored by the analysis (AnalysisOptions::segment_reference).
  EXPECT_EQ(MemberCount<StrainOptions>(), EntriesUnder("analysis.strain.") + 1);
  EXPECT_EQ(MemberCount<TemporalOptions>(), EntriesUnder("analysis.temporal."));
  EXPECT_EQ(MemberCount<SpatioTemporalOptions>(), EntriesUnder("analysis.spatiotemporal."));
  EXPECT_EQ(MemberCount<EvolvingGraphOptions>(), EntriesUnder("analysis.graph."));
  EXPECT_EQ(MemberCount<StrainHistogramOptions>(), EntriesUnder("analysis.histograms."));
  // MotionModelOptions::ged is a struct.
  EXPECT_EQ(MemberCount<MotionModelOptions>(), EntriesUnder("model.") + 1);
  EXPECT_EQ(MemberCount<GedOptions>(), EntriesUnder("model.ged."));
  EXPECT_EQ(EntriesUnder(""), 1u);  // histogram_weight
}

TEST(OptionTableTest, KeysFlagsAndMembersAreUnique) {
  std::set<std::string> keys, flags, fields;
  for (const OptionSpec& spec : OptionTable()) {
    EXPECT_TRUE(keys.insert(spec.key).second) << spec.key;
    EXPECT_TRUE(fields.insert(spec.field).second) << spec.field;
    if (!spec.flag.empty()) {
      EXPECT_TRUE(flags.insert(spec.flag).second) << spec.flag;
    }
    EXPECT_FALSE(spec.help.empty()) << spec.key;
    EXPECT_EQ(FindOption(spec.key), &spec);
  }
  EXPECT_EQ(FindOption("no_such_option"), nullptr);
}

TEST(OptionTableTest, TheDefaultsAndEveryPresetAreInRange) {
  for (const MethodOptions& m : {MethodOptions{}, ThesisMethod(), GraphsMethod(), FusedMethod()}) {
    for (OptionGroup g : {OptionGroup::kAnalysis, OptionGroup::kHistograms, OptionGroup::kModel,
                          OptionGroup::kScore}) {
      EXPECT_EQ(OptionGroupError(m, g), "") << m.name;
    }
  }
}

// Each entry reaches its own member: a value set through it reads back, as text too, and leaves
// every other entry's value alone.
TEST(OptionTableTest, EveryEntryReadsBackWhatWasSetThroughIt) {
  const MethodOptions defaults;
  for (const OptionSpec& spec : OptionTable()) {
    const OptionValue value = testing::NonDefaultValue(spec, spec.get(defaults));
    ASSERT_NE(value, spec.get(defaults)) << spec.key;
    MethodOptions m;
    ASSERT_EQ(SetOptionFromText(spec, FormatOptionValue(value), &m), "") << spec.key;
    EXPECT_EQ(spec.get(m), value) << spec.key;
    EXPECT_EQ(OptionGroupError(m, spec.group), "") << spec.key;
    for (const OptionSpec& other : OptionTable()) {
      if (&other != &spec) {
        EXPECT_EQ(other.get(m), other.get(defaults)) << spec.key << other.key;
      }
    }
  }
}

TEST(OptionTableTest, AValueOutOfRangeIsRefusedNamingTheKeyAndTheRange) {
  int bounded = 0;
  for (const OptionSpec& spec : OptionTable()) {
    const std::optional<OptionValue> outside = testing::OutOfRangeValue(spec);
    if (!outside) continue;
    ++bounded;
    MethodOptions m;
    ASSERT_EQ(spec.set(*outside, &m), "") << spec.key;
    EXPECT_FALSE(OptionInRange(spec, *outside)) << spec.key;
    const std::string error = OptionGroupError(m, spec.group);
    EXPECT_THAT(error, HasSubstr(spec.key)) << spec.key;
    EXPECT_THAT(error, HasSubstr(OptionExpectation(spec))) << spec.key;
  }
  EXPECT_GT(bounded, 30);
}

TEST(OptionTableTest, TextThatDoesNotParseSaysWhatWasExpected) {
  MethodOptions m;
  EXPECT_EQ(SetOptionFromText(*FindOption("theta1"), "x", &m), "a finite number");
  EXPECT_EQ(SetOptionFromText(*FindOption("theta1"), "inf", &m), "a finite number");
  EXPECT_EQ(SetOptionFromText(*FindOption("min_segment_voxels"), "1.5", &m), "an integer");
  EXPECT_EQ(SetOptionFromText(*FindOption("histograms"), "maybe", &m), "true or false");
  EXPECT_EQ(SetOptionFromText(*FindOption("ged_mode"), "fast", &m), "auto, exact, beam, bipartite");
  // An int member cannot hold every int64_t.
  EXPECT_THAT(SetOptionFromText(*FindOption("rest_frame"), "4294967296", &m),
              HasSubstr("an integer in [-2147483648, 2147483647]"));
  EXPECT_EQ(m, MethodOptions());
}

TEST(OptionTableTest, TheExpectationStatesTheRange) {
  EXPECT_EQ(OptionExpectation(*FindOption("theta1")), "a finite number in [0, 1]");
  EXPECT_EQ(OptionExpectation(*FindOption("fill_holes_fraction")), "a finite number in [0, 1)");
  EXPECT_EQ(OptionExpectation(*FindOption("hysteresis_ratio")), "a finite number in (0, 1]");
  EXPECT_EQ(OptionExpectation(*FindOption("num_clusters")), "an integer >= 1");
  EXPECT_EQ(OptionExpectation(*FindOption("frame_rate")), "a finite number > 0");
  EXPECT_EQ(OptionExpectation(*FindOption("seed")), "an integer");
  EXPECT_EQ(OptionExpectation(*FindOption("normalization")), "one of gaussian, thesis, none");
}

TEST(OptionTableTest, MessagesNameTheMemberAndTheKeyWhereTheyDiffer) {
  MethodOptions m;
  m.analysis.strain.degenerate_area_ratio = -1;
  EXPECT_EQ(OptionGroupError(m, OptionGroup::kAnalysis),
            "degenerate_area_ratio = -1, expected a finite number >= 0 (option degenerate_ratio)");
  m = {};
  m.analysis.temporal.theta1 = 1.5;
  EXPECT_EQ(OptionGroupError(m, OptionGroup::kAnalysis),
            "theta1 = 1.5, expected a finite number in [0, 1]");
  m = {};
  m.analysis.histograms.bins = 0;
  EXPECT_EQ(OptionGroupError(m, OptionGroup::kHistograms),
            "histogram bins = 0, expected an integer in [1, 256] (option histogram_bins)");
}

TEST(OptionTableTest, FrameRateAndFixedSigmaAreNoMethodOptions) {
  const std::vector<std::string> keys = MethodOptionKeys();
  for (const char* key : {"frame_rate", "fixed_sigma"}) {
    EXPECT_EQ(std::count(keys.begin(), keys.end(), key), 0) << key;
    MethodOptions m;
    EXPECT_THAT(SetMethodOption(key, "2", &m), StatusIs(absl::StatusCode::kInvalidArgument));
  }
  EXPECT_THAT(DescribeMethod(MethodOptions()), ::testing::Not(HasSubstr("frame_rate")));
}

}  // namespace
}  // namespace gallop
