// Tests of the method presets and the score they rank by (core/method.h).
#include "core/method.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "absl/strings/str_cat.h"
#include "core/synthetic/tube.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;
using ::testing::Not;

TEST(MethodTest, WithoutANameTheBenchmarksBestIsUsed) {
  // gallop and gallopd start from "default" unless told otherwise: the fused method.
  const MethodOptions named = *MethodByName("default");
  EXPECT_EQ(named.name, "fused");
  EXPECT_EQ(DescribeMethod(named), DescribeMethod(FusedMethod()));
  EXPECT_EQ(DescribeMethod(DefaultMethod()), DescribeMethod(FusedMethod()));
  EXPECT_EQ(MethodByName("GRAPHS")->name, "graphs");
  EXPECT_THAT(MethodByName("best").status().message(),
              HasSubstr("known methods: default, fused, graphs, motion, thesis"));
}

TEST(MethodTest, OnlyTheFusedPresetWeighsInHistograms) {
  EXPECT_EQ(ThesisMethod().histogram_weight, 0);
  EXPECT_FALSE(ThesisMethod().analysis.compute_histograms);
  EXPECT_EQ(GraphsMethod().histogram_weight, 0);
  EXPECT_FALSE(GraphsMethod().analysis.compute_histograms);
  const MethodOptions fused = *MethodByName("Fused");
  EXPECT_EQ(fused.name, "fused");
  EXPECT_TRUE(fused.analysis.compute_histograms);
  EXPECT_GT(fused.histogram_weight, 0);
  EXPECT_THAT(ValidateMethodScore(fused), IsOk());
  // Everything else is the graphs method's, so the two share graphs and models.
  MethodOptions stripped = fused;
  stripped.name = "graphs";
  stripped.histogram_weight = 0;
  stripped.analysis.compute_histograms = false;
  stripped.analysis.histograms = GraphsMethod().analysis.histograms;
  EXPECT_EQ(DescribeMethod(stripped), DescribeMethod(GraphsMethod()));
}

TEST(MethodTest, HistogramKeysAreSetByNameAndDescribed) {
  MethodOptions m = GraphsMethod();
  ASSERT_THAT(SetMethodOption("histograms=true", &m), IsOk());
  ASSERT_THAT(SetMethodOption("histogram_bins=8", &m), IsOk());
  ASSERT_THAT(SetMethodOption("histogram_smoothing=240", &m), IsOk());
  ASSERT_THAT(SetMethodOption("histogram_noise_sigma_factor=1.5", &m), IsOk());
  ASSERT_THAT(SetMethodOption("histogram_lag_seconds=0.25", &m), IsOk());
  ASSERT_THAT(SetMethodOption("histogram_weight=0.5", &m), IsOk());
  EXPECT_EQ(m.name, "custom");
  EXPECT_TRUE(m.analysis.compute_histograms);
  EXPECT_EQ(m.analysis.histograms.bins, 8);
  EXPECT_EQ(m.analysis.histograms.surface_smoothing_iterations, 240);
  EXPECT_EQ(m.analysis.histograms.noise_sigma_factor, 1.5);
  EXPECT_EQ(m.analysis.histograms.lag_seconds, 0.25);
  EXPECT_EQ(m.histogram_weight, 0.5);
  const std::string d = DescribeMethod(m);
  EXPECT_THAT(d, HasSubstr("histograms=true histogram_bins=8 histogram_smoothing=240"));
  EXPECT_THAT(d, HasSubstr("histogram_weight=0.5"));
}

TEST(MethodTest, TheHistogramWidthIsDescribedOnlyWhereItIsSet) {
  // Servers store the description and redo every analysis whose stored text differs: a key
  // added later must not change the text of the methods that leave it at 0.
  EXPECT_THAT(DescribeMethod(GraphsMethod()), Not(HasSubstr("histogram_sigma")));
  EXPECT_THAT(DescribeMethod(ThesisMethod()), Not(HasSubstr("histogram_sigma")));
  EXPECT_THAT(DescribeMethod(FusedMethod()), HasSubstr("histogram_sigma=1.5"));
  MethodOptions m = GraphsMethod();
  ASSERT_THAT(SetMethodOption("histogram_sigma=0.45", &m), IsOk());
  EXPECT_EQ(m.analysis.histograms.sigma, 0.45);
  EXPECT_THAT(DescribeMethod(m), HasSubstr("histogram_sigma=0.45"));
  EXPECT_FALSE(SetMethodOption("histogram_sigma=wide", &m).ok());
  // Every key is still listed with its value.
  bool listed = false;
  for (const auto& [key, value] : MethodOptionValues(GraphsMethod())) {
    if (key == "histogram_sigma") listed = value == "0";
  }
  EXPECT_TRUE(listed);
}

TEST(MethodTest, TheMotionPresetIsFusedWithAFrameCodebook) {
  const MethodOptions motion = *MethodByName("MOTION");
  EXPECT_EQ(motion.name, "motion");
  EXPECT_GT(motion.model.frame_codes, 0);
  EXPECT_THAT(ValidateMethodScore(motion), IsOk());
  MethodOptions stripped = motion;
  stripped.name = "fused";
  stripped.model.frame_codes = 0;
  stripped.model.frame_code_gap_beta = FusedMethod().model.frame_code_gap_beta;
  stripped.model.frame_code_step_seconds = 0;
  EXPECT_EQ(stripped, FusedMethod());
  // The other presets have no codebook, and their stored description does not change.
  for (const MethodOptions& m : {ThesisMethod(), GraphsMethod(), FusedMethod()}) {
    EXPECT_EQ(m.model.frame_codes, 0) << m.name;
    EXPECT_THAT(DescribeMethod(m), Not(HasSubstr("frame_code"))) << m.name;
  }
  EXPECT_THAT(DescribeMethod(motion),
              HasSubstr(absl::StrCat("frame_codes=", motion.model.frame_codes)));
}

TEST(MethodTest, AFrameCodebookNeedsHistograms) {
  MethodOptions m = GraphsMethod();
  ASSERT_THAT(SetMethodOption("frame_codes=16", &m), IsOk());
  EXPECT_EQ(m.model.frame_codes, 16);
  EXPECT_THAT(ValidateMethodScore(m).message(), HasSubstr("frame_codes = 16 needs histograms"));
  m.analysis.compute_histograms = true;
  EXPECT_THAT(ValidateMethodScore(m), IsOk());
}

TEST(MethodTest, AHistogramWeightNeedsHistogramsAndAUnitRange) {
  MethodOptions m = GraphsMethod();
  m.histogram_weight = 0.5;
  EXPECT_THAT(ValidateMethodScore(m).message(), HasSubstr("needs histograms=true"));
  m.analysis.compute_histograms = true;
  EXPECT_THAT(ValidateMethodScore(m), IsOk());
  m.histogram_weight = 1.5;
  EXPECT_THAT(ValidateMethodScore(m).message(), HasSubstr("histogram_weight = 1.5"));
  m.histogram_weight = -0.1;
  EXPECT_THAT(ValidateMethodScore(m), StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(MethodTest, TheScoreIsRhoUnlessHistogramsAreWeighedIn) {
  EXPECT_EQ(MotionScore(GraphsMethod(), 0.3, 0.9), 0.3);
  const MethodOptions fused = FusedMethod();
  const double w = fused.histogram_weight;
  EXPECT_DOUBLE_EQ(MotionScore(fused, 0.3, 0.9), w * 0.9 + (1 - w) * 0.3);
  EXPECT_DOUBLE_EQ(MotionScore(fused, 1, 1), 1);
  EXPECT_DOUBLE_EQ(MotionScore(fused, 0, 0), 0);
}

TEST(MethodTest, TheFusedAnalysisKeepsTheHistogramsOfItsOptions) {
  const DeformingMesh tube = synthetic::Figure522Tube();
  MethodOptions fused = FusedMethod();
  fused.analysis.frame_rate = 24;
  const Analysis a = AnalyzeMesh(tube, fused.analysis);
  const Eigen::MatrixXd expected = *ComputeStrainHistograms(tube, 24, fused.analysis.histograms);
  EXPECT_EQ(a.histograms, expected);
  EXPECT_EQ(a.histograms.rows(), tube.num_frames() - 8);  // 0.3 s = 7.2 frames back
  // The graphs are the default method's: the histograms are a channel of their own.
  const Analysis plain = AnalyzeMesh(tube, [] {
    AnalysisOptions o = GraphsMethod().analysis;
    o.frame_rate = 24;
    return o;
  }());
  EXPECT_EQ(plain.histograms.size(), 0);
  EXPECT_EQ(KeyFrameRanges(plain.graph).size(), KeyFrameRanges(a.graph).size());
  EXPECT_DOUBLE_EQ(HistogramAffinity(a.histograms, a.histograms), 1.0);
}

TEST(MethodTest, HistogramOptionsOutOfRangeAreNamedByTheAnalysisCheck) {
  AnalysisOptions o = FusedMethod().analysis;
  o.histograms.bins = 0;
  const absl::Status s = ValidateAnalysisOptions(o, 10);
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kOutOfRange));
  EXPECT_THAT(s.message(), HasSubstr("histogram bins = 0"));
  o.compute_histograms = false;  // not computed: not checked
  EXPECT_THAT(ValidateAnalysisOptions(o, 10), IsOk());
}

}  // namespace
}  // namespace gallop
