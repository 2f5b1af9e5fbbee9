// Tests of the frame codebook of the motion model (MotionModelOptions::frame_codes) and of the
// histogram channel that scores with it (core/histogram_channel.h).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/analysis/strain_histograms.h"
#include "core/histogram_channel.h"
#include "core/similarity/kmeans.h"
#include "core/similarity/motion_model.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

constexpr int kBins = 16;

// A histogram row: a bump of unit mass around bin `centre` (fractional), plus a small
// deterministic ripple `seed` so that no two rows are equal.
Eigen::RowVectorXd Bump(double centre, int seed) {
  Eigen::RowVectorXd row(kBins);
  for (int b = 0; b < kBins; ++b) {
    row[b] = std::exp(-0.5 * (b - centre) * (b - centre)) + 1e-3 * ((seed * 7 + b * 3) % 5);
  }
  return row / row.sum();
}

// An animation of `frames` rows whose bump moves through `path` (bin centres), one pose per
// `frames_per_pose` frames, linearly between poses, cycling.
Eigen::MatrixXd Motion(const std::vector<double>& path, int frames, double frames_per_pose,
                       int seed) {
  Eigen::MatrixXd h(frames, kBins);
  const int n = static_cast<int>(path.size());
  for (int f = 0; f < frames; ++f) {
    const double t = f / frames_per_pose;
    const int i = static_cast<int>(std::floor(t)) % n;
    const double u = t - std::floor(t);
    h.row(f) = Bump((1 - u) * path[i] + u * path[(i + 1) % n], seed + f);
  }
  return h;
}

// Three motions that visit different bins in different orders.
std::vector<Eigen::MatrixXd> Library() {
  return {Motion({1, 4, 7, 4}, 90, 6, 0), Motion({13, 10, 8, 10}, 90, 6, 100),
          Motion({2, 12, 2, 9}, 90, 6, 200)};
}

std::vector<Graph> SomeGraphs() {
  return {testing::MakeGraph(1, {}), testing::MakeGraph(2, {{0, 1}}),
          testing::MakeGraph(3, {{0, 1}, {1, 2}}), testing::MakeGraph(3, {{0, 1}, {0, 2}, {1, 2}})};
}

MotionModelOptions CodeOptions(int codes = 12) {
  MotionModelOptions options;
  options.num_clusters = 2;
  options.frame_codes = codes;
  return options;
}

MotionModel TrainWithCodes(const MotionModelOptions& options = CodeOptions()) {
  absl::StatusOr<MotionModel> model = MotionModel::Train(SomeGraphs(), Library(), options);
  EXPECT_THAT(model, IsOk());
  return *std::move(model);
}

TEST(FrameCodebookTest, EachRowGetsItsNearestCentreAmongTheAskedCodes) {
  const MotionModel model = TrainWithCodes();
  ASSERT_TRUE(model.has_frame_codes());
  EXPECT_EQ(model.frame_centres().rows(), 12);
  EXPECT_EQ(model.frame_centres().cols(), kBins);
  const Eigen::MatrixXd h = Library()[1];
  const std::vector<int> codes = model.FrameCodes(h, 30);
  ASSERT_EQ(codes.size(), static_cast<size_t>(h.rows()));
  for (Eigen::Index r = 0; r < h.rows(); ++r) {
    EXPECT_EQ(codes[r], NearestCentre(model.frame_centres(), h.row(r).transpose())) << r;
  }
  // Code 0 is the first training row's, as graph labels are numbered by first appearance.
  EXPECT_EQ(model.FrameCodes(Library()[0], 30)[0], 0);
  // Rows of another bin count have no codes.
  EXPECT_TRUE(model.FrameCodes(Eigen::MatrixXd::Constant(3, 8, 0.125), 30).empty());
}

TEST(FrameCodebookTest, TheAffinityPeaksOnTheDiagonalAndAveragesZero) {
  const MotionModel model = TrainWithCodes();
  const ScoringScheme& s = model.frame_scoring();
  const Eigen::Index k = s.substitution.rows();
  ASSERT_EQ(k, 12);
  EXPECT_TRUE(s.substitution.isApprox(s.substitution.transpose()));
  EXPECT_NEAR(s.substitution.mean(), 0, 1e-12);
  for (Eigen::Index a = 0; a < k; ++a) {
    for (Eigen::Index b = 0; b < k; ++b) {
      if (a != b) {
        EXPECT_LT(s.substitution(a, b), s.substitution(a, a)) << a << ", " << b;
      }
    }
  }
  EXPECT_NEAR(s.gap, 0.08 * s.substitution(0, 0), 1e-12);
}

TEST(FrameCodebookTest, TheSameSeedGivesTheSameCodesAndBlob) {
  const MotionModel a = TrainWithCodes();
  const MotionModel b = TrainWithCodes();
  EXPECT_EQ(a.Serialize(), b.Serialize());
  for (const Eigen::MatrixXd& h : Library()) EXPECT_EQ(a.FrameCodes(h, 30), b.FrameCodes(h, 30));
}

TEST(FrameCodebookTest, SerializeRoundTripKeepsTheCodebook) {
  MotionModelOptions options = CodeOptions();
  options.frame_code_gap_beta = 0.2;
  options.frame_code_step_seconds = 0.05;
  const MotionModel model = TrainWithCodes(options);
  const std::string blob = model.Serialize();
  EXPECT_EQ(blob.substr(8, 4), std::string("\x02\x00\x00\x00", 4));
  absl::StatusOr<MotionModel> copy = MotionModel::Deserialize(blob);
  ASSERT_THAT(copy, IsOk());
  EXPECT_EQ(copy->Serialize(), blob);
  EXPECT_EQ(copy->options(), options);
  EXPECT_EQ(copy->frame_centres(), model.frame_centres());
  EXPECT_EQ(copy->frame_scoring().substitution, model.frame_scoring().substitution);
  EXPECT_EQ(copy->frame_scoring().gap, model.frame_scoring().gap);
  for (const Eigen::MatrixXd& h : Library()) {
    EXPECT_EQ(copy->FrameCodes(h, 24), model.FrameCodes(h, 24));
  }
}

TEST(FrameCodebookTest, EveryTruncationOfACodebookBlobIsDataLoss) {
  const std::string blob = TrainWithCodes().Serialize();
  for (size_t length = 0; length < blob.size(); ++length) {
    EXPECT_THAT(MotionModel::Deserialize(std::string_view(blob).substr(0, length)),
                StatusIs(absl::StatusCode::kDataLoss))
        << length;
  }
}

TEST(FrameCodebookTest, AVersion1BlobLoadsAsAModelWithoutCodebook) {
  const std::filesystem::path path =
      std::filesystem::path(GALLOP_TESTDATA_DIR) / "motion_model_v1.bin";
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in.good()) << "missing fixture " << path;
  const std::string blob((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  absl::StatusOr<MotionModel> model = MotionModel::Deserialize(blob);
  ASSERT_THAT(model, IsOk());
  EXPECT_FALSE(model->has_frame_codes());
  EXPECT_EQ(model->options().frame_codes, 0);
  EXPECT_TRUE(model->FrameCodes(Library()[0], 30).empty());
  // Written again it is a version-2 blob that reads back equal.
  const std::string v2 = model->Serialize();
  EXPECT_EQ(v2.substr(8, 4), std::string("\x02\x00\x00\x00", 4));
  absl::StatusOr<MotionModel> again = MotionModel::Deserialize(v2);
  ASSERT_THAT(again, IsOk());
  EXPECT_EQ(again->training_labels(), model->training_labels());
  EXPECT_EQ(again->Serialize(), v2);
}

TEST(FrameCodebookTest, TrainingRejectsMissingOrMalformedHistograms) {
  EXPECT_THAT(MotionModel::Train(SomeGraphs(), {}, CodeOptions()),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("no training animation")));
  std::vector<Eigen::MatrixXd> mixed = Library();
  mixed[1] = Eigen::MatrixXd::Constant(4, 8, 0.125);
  EXPECT_THAT(MotionModel::Train(SomeGraphs(), mixed, CodeOptions()),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("training animation 1 has histograms of 8 bins")));
  std::vector<Eigen::MatrixXd> nan = Library();
  nan[2](3, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(MotionModel::Train(SomeGraphs(), nan, CodeOptions()),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("training animation 2 has a histogram entry that is not finite")));
  MotionModelOptions negative = CodeOptions();
  negative.frame_codes = -1;
  EXPECT_THAT(MotionModel::Train(SomeGraphs(), Library(), negative),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("frame_codes = -1")));
  MotionModelOptions step = CodeOptions();
  step.frame_code_step_seconds = -0.1;
  EXPECT_THAT(MotionModel::Train(SomeGraphs(), Library(), step),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("frame_code_step_seconds")));
  // Without frame codes the histograms are not needed.
  MotionModelOptions none = CodeOptions();
  none.frame_codes = 0;
  absl::StatusOr<MotionModel> plain = MotionModel::Train(SomeGraphs(), {}, none);
  ASSERT_THAT(plain, IsOk());
  EXPECT_FALSE(plain->has_frame_codes());
}

TEST(FrameCodebookTest, AClipAtTwiceTheRateWithItsRateKnownGetsItsSourcesCodes) {
  MotionModelOptions options = CodeOptions();
  options.frame_code_step_seconds = 1.0 / 30;
  const MotionModel model = TrainWithCodes(options);
  const Eigen::MatrixXd source = Library()[2];
  // Each source row shown for two frames: the source played at 60 fps.
  Eigen::MatrixXd doubled(2 * source.rows(), kBins);
  for (Eigen::Index r = 0; r < source.rows(); ++r) {
    doubled.row(2 * r) = source.row(r);
    doubled.row(2 * r + 1) = source.row(r);
  }
  EXPECT_EQ(model.FrameCodes(doubled, 60), model.FrameCodes(source, 30));
  // One code per row at 30 fps; at 15 fps a frame lasts two steps.
  EXPECT_EQ(model.FrameCodes(source, 30).size(), static_cast<size_t>(source.rows()));
  const std::vector<int> half = model.FrameCodes(source, 15);
  ASSERT_EQ(half.size(), static_cast<size_t>(2 * source.rows()));  // each row twice
  EXPECT_EQ(half[0], half[1]);
  // Without a frame rate there is no time step to sample at.
  EXPECT_TRUE(model.FrameCodes(source, 0).empty());
}

TEST(HistogramChannelTest, AClipRanksTheAnimationItWasCutFromFirst) {
  const MotionModel model = TrainWithCodes();
  const std::vector<Eigen::MatrixXd> library = Library();
  for (size_t source = 0; source < library.size(); ++source) {
    // The middle half of the source, one frame of ripple different.
    Eigen::MatrixXd clip = library[source].middleRows(20, 45);
    clip.row(7) = Bump(5.5, 999);
    HistogramChannel channel(clip, 30, &model);
    ASSERT_TRUE(channel.codes());
    std::vector<double> affinity;
    for (const Eigen::MatrixXd& candidate : library) {
      affinity.push_back(channel.Affinity(candidate, 30).value());
      EXPECT_GE(affinity.back(), 0);
      EXPECT_LE(affinity.back(), 1);
    }
    for (size_t c = 0; c < library.size(); ++c) {
      if (c != source) {
        EXPECT_GT(affinity[source], affinity[c]) << source << " vs " << c;
      }
    }
  }
  // An animation is alike to itself exactly.
  EXPECT_DOUBLE_EQ(HistogramChannelAffinity(library[1], 30, library[1], 30, &model), 1.0);
  // An animation without rows is alike to nothing.
  EXPECT_EQ(HistogramChannelAffinity(Eigen::MatrixXd(0, kBins), 30, library[1], 30, &model), 0);
}

TEST(HistogramChannelTest, WithoutACodebookItIsTheSubsequenceDtwAffinity) {
  MotionModelOptions options = CodeOptions();
  options.frame_codes = 0;
  absl::StatusOr<MotionModel> model = MotionModel::Train(SomeGraphs(), {}, options);
  ASSERT_THAT(model, IsOk());
  const std::vector<Eigen::MatrixXd> library = Library();
  const Eigen::MatrixXd clip = library[0].middleRows(10, 30);
  const MotionModel* trained = &*model;
  for (const MotionModel* m : {static_cast<const MotionModel*>(nullptr), trained}) {
    HistogramChannel channel(clip, 30, m);
    EXPECT_FALSE(channel.codes());
    for (const Eigen::MatrixXd& candidate : library) {
      EXPECT_EQ(channel.Affinity(candidate, 30).value(), HistogramAffinity(clip, candidate));
    }
  }
}

}  // namespace
}  // namespace gallop
