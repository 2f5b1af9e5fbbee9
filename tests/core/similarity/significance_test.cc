#include "core/similarity/significance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

// n draws of a Gumbel of maxima by the inverse of its distribution function.
std::vector<double> GumbelDraws(double location, double scale, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(1e-12, 1.0);
  std::vector<double> x(n);
  for (double& v : x) v = location - scale * std::log(-std::log(uniform(rng)));
  return x;
}

TEST(SignificanceTest, FitRecoversTheLocationAndScaleOfGumbelScores) {
  const std::vector<double> x = GumbelDraws(0.6, 0.05, 20000, 1);
  const absl::StatusOr<GumbelFit> fit = FitGumbel(x);
  ASSERT_THAT(fit, IsOk());
  EXPECT_NEAR(fit->location, 0.6, 0.002);
  EXPECT_NEAR(fit->scale, 0.05, 0.001);
  EXPECT_EQ(fit->samples, 20000);
  // The tail the E-values rest on: P(S >= location + 3 scale) = 1 - exp(-e^-3).
  EXPECT_NEAR(GumbelSurvival(*fit, 0.75), -std::expm1(-std::exp(-3.0)), 0.003);
  EXPECT_DOUBLE_EQ(GumbelSurvival(*fit, -1e9), 1.0);
  EXPECT_GE(GumbelSurvival(*fit, 1e9), 0.0);
}

TEST(SignificanceTest, FitIsInvariantToShiftAndScaleOfTheScores) {
  std::vector<double> x = GumbelDraws(2.0, 0.3, 500, 2);
  const absl::StatusOr<GumbelFit> a = FitGumbel(x);
  for (double& v : x) v = 100 + 10 * v;
  const absl::StatusOr<GumbelFit> b = FitGumbel(x);
  ASSERT_THAT(a, IsOk());
  ASSERT_THAT(b, IsOk());
  EXPECT_NEAR(b->location, 100 + 10 * a->location, 1e-6);
  EXPECT_NEAR(b->scale, 10 * a->scale, 1e-6);
}

TEST(SignificanceTest, HitsAmongChanceScoresGetSmallEValuesAndChanceDoesNot) {
  std::vector<double> scores = GumbelDraws(0.5, 0.04, 300, 3);
  // 15, 17.5 and 20 scales above the location: P = e^-15 ... e^-20, E about 1e-4 ... 1e-6.
  scores.insert(scores.begin() + 17, 1.2);
  scores.push_back(1.1);
  scores.push_back(1.3);
  const absl::StatusOr<SearchSignificance> s = SearchEValues(scores);
  ASSERT_THAT(s, IsOk());
  ASSERT_EQ(s->e_values.size(), scores.size());
  EXPECT_NEAR(std::log(s->e_values[17]), std::log(303 * std::exp(-17.5)), 1.5);
  EXPECT_LT(s->e_values[scores.size() - 2], 1e-3);
  EXPECT_LT(s->e_values.back(), 1e-5);
  EXPECT_GE(s->excluded, 3);
  // Among 300 chance scores, about 0.01 of one is expected below E = 0.01.
  int chance_hits = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    if (i == 17 || i + 2 >= scores.size()) continue;
    chance_hits += s->e_values[i] < 0.01;
  }
  EXPECT_LE(chance_hits, 1);
  EXPECT_NEAR(s->fit.location, 0.5, 0.01);
  // A higher score never gets a larger E-value.
  EXPECT_LT(s->e_values.back(), s->e_values[17]);
}

TEST(SignificanceTest, RefusesCorporaTooSmallOrTooUniformToTellChanceFromAHit) {
  const std::vector<double> few = GumbelDraws(0.5, 0.04, kMinNullScores - 1, 4);
  const absl::StatusOr<SearchSignificance> small = SearchEValues(few);
  EXPECT_THAT(small, StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("at least 20")));
  const std::vector<double> flat(50, 0.7);
  EXPECT_THAT(SearchEValues(flat), StatusIs(absl::StatusCode::kFailedPrecondition));
  const std::vector<double> two = {0.1, 0.2};
  EXPECT_THAT(FitGumbel(two), StatusIs(absl::StatusCode::kFailedPrecondition));
  const std::vector<double> bad = {0.1, 0.2, NAN};
  EXPECT_THAT(FitGumbel(bad), StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(SignificanceTest, ChanceScaleRisesWithTheScoreAndStaysFiniteAtOne) {
  EXPECT_EQ(ChanceScale(0), 0);
  double previous = ChanceScale(0);
  for (double s : {0.1, 0.5, 0.9, 0.99, 0.999999, 1.0}) {
    const double t = ChanceScale(s);
    EXPECT_GT(t, previous) << s;
    EXPECT_TRUE(std::isfinite(t)) << s;
    previous = t;
  }
  EXPECT_EQ(ChanceScale(1.5), ChanceScale(1));
  EXPECT_NEAR(ChanceScale(1 - std::exp(-2.0)), 2, 1e-12);
}

}  // namespace
}  // namespace gallop
