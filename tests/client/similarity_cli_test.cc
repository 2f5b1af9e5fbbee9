// Tests of `gallop compare`, `gallop train` and `gallop rank` (client/compare_command.h,
// train_command.h, rank_command.h, method_flags.h, similarity_report.h), in process, on the
// bending tubes and a few small synthetic quadrupeds written to a temporary folder.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "client/command_status.h"
#include "client/compare_command.h"
#include "client/heatmap_png.h"
#include "client/method_flags.h"
#include "client/rank_command.h"
#include "client/similarity_report.h"
#include "client/synth_command.h"
#include "client/train_command.h"
#include "core/analysis/strain_histograms.h"
#include "core/method.h"
#include "core/similarity/motion_model.h"
#include "tests/client/synth_files.h"
#include "tests/test_support.h"

namespace gallop::client {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

const AnalyzedAnimation& Analyzed(const std::string& name) {
  static auto* cache = new std::map<std::string, AnalyzedAnimation>();
  auto it = cache->find(name);
  if (it == cache->end()) {
    std::ostringstream log;
    absl::StatusOr<AnalyzedAnimation> a =
        ReadAndAnalyze(Files::Get().Path(name), {}, GraphsMethod().analysis, log, false);
    EXPECT_THAT(a, IsOk());
    it = cache->emplace(name, *std::move(a)).first;
  }
  return it->second;
}

// `gallop <args>` in process, registered as main.cc registers it; output in `out`.
absl::Status RunCli(std::vector<std::string> args, std::string* out) {
  CLI::App app;
  app.require_subcommand(1);
  CompareFlags compare_flags;
  TrainFlags train_flags;
  RankFlags rank_flags;
  CLI::App* compare = AddCompareCommand(app, compare_flags);
  CLI::App* train = AddTrainCommand(app, train_flags);
  CLI::App* rank = AddRankCommand(app, rank_flags);
  args.insert(args.begin(), "gallop");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    return UsageError(e.what());
  }
  std::ostringstream o, log;
  absl::Status status;
  if (compare->parsed()) status = RunCompare(compare_flags, o, log);
  if (train->parsed()) status = RunTrain(train_flags, o, log);
  if (rank->parsed()) status = RunRank(rank_flags, o, log);
  *out = o.str();
  return status;
}

TEST(SimilarityCliTest, AnAnimationComparedWithItselfHasRhoOneAndMatchesEveryFrame) {
  const AnalyzedAnimation& tube = Analyzed(kTube522Name);
  absl::StatusOr<CompareReport> r =
      CompareAnimations(tube, tube, GraphsMethod(), nullptr, Aligner::kSmithWaterman);
  ASSERT_THAT(r, IsOk());
  EXPECT_DOUBLE_EQ(r->rho, 1.0);
  EXPECT_DOUBLE_EQ(r->delta_ab, r->delta_aa);
  EXPECT_EQ(r->mode, "pairwise");
  ASSERT_EQ(r->matched_frames.size(), 1u);
  EXPECT_EQ(r->matched_frames[0].first.first, 0);
  EXPECT_EQ(r->matched_frames[0].first.last, tube.frames - 1);
  EXPECT_EQ(r->matched_frames[0].second.first, 0);
  EXPECT_EQ(r->matched_frames[0].second.last, tube.frames - 1);
}

TEST(SimilarityCliTest, ModelModeRhoIsSymmetricAndWithinZeroOne) {
  const AnalyzedAnimation& a = Analyzed(kTube520Name);
  const AnalyzedAnimation& b = Analyzed(kTube522Name);
  absl::StatusOr<MotionModel> model = TrainOnAnimations({a, b}, GraphsMethod());
  ASSERT_THAT(model, IsOk());
  absl::StatusOr<CompareReport> ab =
      CompareAnimations(a, b, GraphsMethod(), &*model, Aligner::kSmithWaterman);
  absl::StatusOr<CompareReport> ba =
      CompareAnimations(b, a, GraphsMethod(), &*model, Aligner::kSmithWaterman);
  ASSERT_THAT(ab, IsOk());
  ASSERT_THAT(ba, IsOk());
  EXPECT_EQ(ab->mode, "model");
  EXPECT_DOUBLE_EQ(ab->rho, ba->rho);
  EXPECT_GE(ab->rho, 0.0);
  EXPECT_LE(ab->rho, 1.0);
  EXPECT_LE(ab->delta_ab, std::min(ab->delta_aa, ab->delta_bb) + 1e-9);
}

TEST(SimilarityCliTest, MdtwMatchesRunFromFirstToLastFramesAndDtwGivesADistance) {
  const AnalyzedAnimation& a = Analyzed(kTube520Name);
  const AnalyzedAnimation& b = Analyzed("pony-walk-syn");
  for (Aligner aligner : {Aligner::kDtw, Aligner::kMdtw}) {
    absl::StatusOr<CompareReport> r = CompareAnimations(a, b, GraphsMethod(), nullptr, aligner);
    ASSERT_THAT(r, IsOk());
    EXPECT_EQ(r->aligner, AlignerName(aligner));
    ASSERT_TRUE(r->dtw_distance.has_value());
    EXPECT_GE(*r->dtw_distance, 0.0);
    ASSERT_FALSE(r->matched_frames.empty());
    for (const auto& [fa, fb] : r->matched_frames) {
      EXPECT_LE(0, fa.first);
      EXPECT_LE(fa.first, fa.last);
      EXPECT_LT(fa.last, a.frames);
      EXPECT_LE(0, fb.first);
      EXPECT_LE(fb.first, fb.last);
      EXPECT_LT(fb.last, b.frames);
    }
    if (aligner == Aligner::kMdtw) {
      EXPECT_EQ(r->matched_frames.front().first.first, 0);
      EXPECT_EQ(r->matched_frames.front().second.first, 0);
      EXPECT_EQ(r->matched_frames.back().first.last, a.frames - 1);
      EXPECT_EQ(r->matched_frames.back().second.last, b.frames - 1);
    }
  }
}

TEST(SimilarityCliTest, RankCorpusPutsTheQueryFirstAndOrdersByRho) {
  std::vector<AnalyzedAnimation> corpus = {Analyzed(kTube520Name), Analyzed("pony-walk-syn"),
                                           Analyzed(kTube522Name), Analyzed("pony-head-nod-syn")};
  absl::StatusOr<MotionModel> model = TrainOnAnimations(corpus, GraphsMethod());
  ASSERT_THAT(model, IsOk());
  const RankReport report = RankCorpus(Analyzed("pony-walk-syn"), corpus, *model, GraphsMethod());
  ASSERT_EQ(report.results.size(), 4u);
  EXPECT_EQ(report.results[0].path, Files::Get().Path("pony-walk-syn"));
  EXPECT_DOUBLE_EQ(report.results[0].rho, 1.0);
  for (size_t k = 0; k < report.results.size(); ++k) {
    EXPECT_EQ(report.results[k].score, report.results[k].rho);
    EXPECT_FALSE(report.results[k].histogram_affinity.has_value());
    if (k > 0) {
      EXPECT_GE(report.results[k - 1].rho, report.results[k].rho);
    }
  }
}

TEST(SimilarityCliTest, TheFusedMethodRanksByTheMixOfRhoAndHistogramAffinity) {
  const MethodOptions fused = FusedMethod();
  const auto analyzed = [&](const std::string& name) {
    std::ostringstream log;
    absl::StatusOr<AnalyzedAnimation> a =
        ReadAndAnalyze(Files::Get().Path(name), {}, fused.analysis, log, false);
    EXPECT_THAT(a, IsOk());
    return *std::move(a);
  };
  std::vector<AnalyzedAnimation> corpus = {analyzed(kTube520Name), analyzed("pony-walk-syn"),
                                           analyzed(kTube522Name), analyzed("pony-head-nod-syn")};
  for (const AnalyzedAnimation& a : corpus) {
    // One per frame from the first with a pose 0.3 s back.
    EXPECT_EQ(a.histograms.rows(),
              a.frames - FirstHistogramFrame(a.frames, 0.3 * fused.analysis.frame_rate))
        << a.path;
    EXPECT_EQ(a.histograms.cols(), 16) << a.path;
  }
  absl::StatusOr<MotionModel> model = TrainOnAnimations(corpus, fused);
  ASSERT_THAT(model, IsOk());
  const RankReport report = RankCorpus(corpus[1], corpus, *model, fused);
  ASSERT_EQ(report.results.size(), 4u);
  EXPECT_EQ(report.results[0].path, corpus[1].path);
  EXPECT_DOUBLE_EQ(report.results[0].score, 1.0);  // rho 1, histograms found exactly
  for (size_t k = 0; k < report.results.size(); ++k) {
    const RankResult& r = report.results[k];
    ASSERT_TRUE(r.histogram_affinity.has_value()) << r.path;
    EXPECT_GE(*r.histogram_affinity, 0.0);
    EXPECT_LE(*r.histogram_affinity, 1.0);
    const double w = fused.histogram_weight;
    EXPECT_NEAR(r.score, w * *r.histogram_affinity + (1 - w) * r.rho, 1e-12) << r.path;
    if (k > 0) {
      EXPECT_GE(report.results[k - 1].score, r.score);
    }
  }
}

TEST(SimilarityCliTest, AHistogramWeightWithoutHistogramsIsAUsageError) {
  std::string out;
  const absl::Status s = RunCli({"rank", Files::Get().Path(kTube520Name), Files::Get().dir(), "-q",
                                 "--method", "graphs", "--method-option", "histogram_weight=0.5"},
                                &out);
  EXPECT_EQ(ExitCodeFor(s), kExitUsageError) << s;
  EXPECT_THAT(s.message(), HasSubstr("histogram_weight = 0.5 needs histograms=true"));
}

TEST(SimilarityCliTest, FusedRankJsonCarriesScoreAndHistogramAffinity) {
  std::string out;
  const absl::Status s = RunCli({"rank", Files::Get().Path("pony-walk-syn"), Files::Get().dir(),
                                 "--json", "-q", "--method", "fused"},
                                &out);
  ASSERT_THAT(s, IsOk());
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["method"], "fused");
  ASSERT_EQ(j["results"].size(), 4u);
  EXPECT_EQ(j["results"][0]["path"], Files::Get().Path("pony-walk-syn"));
  for (const nlohmann::json& r : j["results"]) {
    ASSERT_TRUE(r["score"].is_number()) << r;
    ASSERT_TRUE(r["histogram_affinity"].is_number()) << r;
  }
  EXPECT_GE(j["results"][0]["score"].get<double>(), j["results"][1]["score"].get<double>());
}

TEST(SimilarityCliTest, SortRankResultsKeepsInputOrderOnTies) {
  std::vector<RankResult> results(4);
  const double rho[] = {0.5, 0.9, 0.5, 0.9};
  for (int i = 0; i < 4; ++i) {
    results[i].path = std::to_string(i);
    results[i].score = rho[i];
  }
  SortRankResults(&results);
  std::vector<std::string> order;
  for (const RankResult& r : results) order.push_back(r.path);
  EXPECT_THAT(order, ElementsAre("1", "3", "0", "2"));
}

TEST(SimilarityCliTest, CompareJsonHasRhoDeltasMatchedFramesTimingsAndWritesThePng) {
  testing::TempDir tmp;
  const std::string png = (tmp.path() / "matrix.png").string();
  const std::string a = Files::Get().Path(kTube520Name);
  const std::string b = Files::Get().Path("pony-walk-syn");
  std::string out;
  const absl::Status s = RunCli({"compare", a, b, "--json", "-q", "--png-out", png}, &out);
  ASSERT_THAT(s, IsOk());
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["a"], a);
  EXPECT_EQ(j["mode"], "pairwise");
  EXPECT_EQ(j["aligner"], "sw");
  ASSERT_TRUE(j["rho"].is_number());
  EXPECT_GE(j["rho"].get<double>(), 0.0);
  EXPECT_LE(j["rho"].get<double>(), 1.0);
  EXPECT_GE(j["delta_aa"].get<double>(), j["delta_ab"].get<double>());
  EXPECT_GE(j["delta_bb"].get<double>(), j["delta_ab"].get<double>());
  for (const auto& m : j["matched_frames"]) {
    EXPECT_LE(m["a"]["first"].get<int>(), m["a"]["last"].get<int>());
    EXPECT_LT(m["a"]["last"].get<int>(), 60);
    EXPECT_LE(m["b"]["first"].get<int>(), m["b"]["last"].get<int>());
    EXPECT_LT(m["b"]["last"].get<int>(), 16);
  }
  EXPECT_TRUE(j["timings_ms"].contains("total"));
  EXPECT_TRUE(j["timings_ms"].contains("png"));
  // Rows are A's 60 frames, columns B's 16, framed by axes, a colour bar and a legend.
  absl::StatusOr<RgbImage> image = ReadPng(png);
  ASSERT_THAT(image, IsOk());
  const int cell = HeatmapCellPixels(60, 16, HeatmapOptions());
  EXPECT_GT(image->width, 16 * cell);
  EXPECT_GT(image->height, 60 * cell);
  EXPECT_LT(image->width, 16 * cell + 800);
  EXPECT_LT(image->height, 60 * cell + 200);
}

TEST(SimilarityCliTest, CompareTextNamesRhoAndTheMatchedFrames) {
  std::string out;
  const std::string a = Files::Get().Path(kTube522Name);
  const absl::Status s = RunCli({"compare", a, a, "-q", "--aligner", "mdtw"}, &out);
  ASSERT_THAT(s, IsOk());
  EXPECT_THAT(out, HasSubstr("rho = 1.0000"));
  EXPECT_THAT(out, HasSubstr("mdtw distance = 0.0000"));
  EXPECT_THAT(out, HasSubstr("A frames    0-59   <-> B frames    0-59"));
}

TEST(SimilarityCliTest, TrainWritesAModelThatRankUsesQueryFirst) {
  testing::TempDir tmp;
  const std::string model = (tmp.path() / "model.bin").string();
  std::string out;
  absl::Status s = RunCli({"train", Files::Get().dir(), "--out", model, "--json", "-q"}, &out);
  ASSERT_THAT(s, IsOk());
  const nlohmann::json train = nlohmann::json::parse(out);
  ASSERT_EQ(train["animations"].size(), 4u);
  int key_frames = 0;
  for (const auto& a : train["animations"]) key_frames += a["key_frames"].get<int>();
  EXPECT_EQ(train["graphs"], key_frames);
  EXPECT_GE(train["clusters"].get<int>(), 1);
  std::ifstream in(model, std::ios::binary);
  const std::string blob((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(static_cast<int64_t>(blob.size()), train["bytes"].get<int64_t>());
  ASSERT_THAT(MotionModel::Deserialize(blob), IsOk());

  const std::string query = Files::Get().Path("pony-head-nod-syn");
  s = RunCli({"rank", query, Files::Get().dir(), "--model", model, "--json", "-q"}, &out);
  ASSERT_THAT(s, IsOk());
  const nlohmann::json rank = nlohmann::json::parse(out);
  EXPECT_EQ(rank["model"], model);
  const auto& results = rank["results"];
  ASSERT_EQ(results.size(), 4u);
  EXPECT_EQ(results[0]["path"], query);
  EXPECT_DOUBLE_EQ(results[0]["rho"].get<double>(), 1.0);
  for (size_t k = 1; k < results.size(); ++k) {
    EXPECT_GE(results[k - 1]["rho"].get<double>(), results[k]["rho"].get<double>());
    EXPECT_EQ(results[k]["rank"].get<int>(), static_cast<int>(k) + 1);
  }
}

TEST(SimilarityCliTest, RankWithoutAModelTrainsOneOnTheCorpusAndHonoursTop) {
  std::string out;
  const std::string query = Files::Get().Path(kTube520Name);
  const absl::Status s =
      RunCli({"rank", query, Files::Get().dir(), "--top", "2", "--json", "-q"}, &out);
  ASSERT_THAT(s, IsOk());
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["model"], "");
  ASSERT_EQ(j["results"].size(), 2u);
  EXPECT_EQ(j["results"][0]["path"], query);
}

TEST(SimilarityCliTest, ThesisMethodIsTheSpecAndGivenFlagsOverrideThePreset) {
  CLI::App app;
  MethodFlags flags;
  CLI::App* cmd = app.add_subcommand("x");
  AddMethodFlags(cmd, flags);
  const char* argv[] = {"gallop",  "x",   "--method",        "thesis",
                        "--tau-s", "0.3", "--method-option", "num_clusters=3"};
  app.parse(8, argv);
  absl::StatusOr<MethodOptions> method = ResolveMethod(flags);
  ASSERT_THAT(method, IsOk());
  MethodOptions expected = ThesisMethod();
  expected.analysis.spatiotemporal.tau_s = 0.3;
  expected.model.num_clusters = 3;
  EXPECT_EQ(DescribeMethod(*method), DescribeMethod(expected));
  EXPECT_EQ(method->name, "custom");

  CLI::App plain_app;
  MethodFlags plain;
  AddMethodFlags(plain_app.add_subcommand("x"), plain);
  const char* plain_argv[] = {"gallop", "x", "--method", "thesis"};
  plain_app.parse(4, plain_argv);
  method = ResolveMethod(plain);
  ASSERT_THAT(method, IsOk());
  EXPECT_EQ(DescribeMethod(*method), DescribeMethod(ThesisMethod()));
  EXPECT_EQ(method->name, "thesis");
}

TEST(SimilarityCliTest, BadMethodInputOrModelFailWithTheRightCodeAndName) {
  std::string out;
  const std::string a = Files::Get().Path(kTube520Name);
  absl::Status s = RunCli({"compare", a, a, "--method", "fastest", "-q"}, &out);
  EXPECT_EQ(ExitCodeFor(s), kExitUsageError);
  EXPECT_THAT(s.message(), HasSubstr("fastest"));

  s = RunCli({"compare", a, a, "--method-option", "no_such_key=1", "-q"}, &out);
  EXPECT_EQ(ExitCodeFor(s), kExitUsageError);

  const std::string missing = Files::Get().dir() + "/missing.obj";
  s = RunCli({"compare", a, missing, "-q"}, &out);
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(s.message(), HasSubstr(missing));

  testing::TempDir tmp;
  const std::string model = (tmp.path() / "corrupt.bin").string();
  std::ofstream(model) << "not a model";
  s = RunCli({"compare", a, a, "--model", model, "-q"}, &out);
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kDataLoss));
  EXPECT_THAT(s.message(), HasSubstr(model));
  EXPECT_EQ(ExitCodeFor(s), kExitInputError);
}

TEST(SimilarityCliTest, FolderWithPc2FilesExpandsToItsAnimationsInNameOrder) {
  absl::StatusOr<std::vector<std::string>> paths =
      ExpandAnimationPaths({Files::Get().dir(), Files::Get().Path(kTube520Name)});
  ASSERT_THAT(paths, IsOk());
  EXPECT_THAT(*paths,
              ElementsAre(Files::Get().Path("pony-head-nod-syn"),
                          Files::Get().Path("pony-walk-syn"), Files::Get().Path(kTube520Name),
                          Files::Get().Path(kTube522Name), Files::Get().Path(kTube520Name)));
  EXPECT_THAT(ExpandAnimationPaths({Files::Get().dir() + "/nothing"}),
              StatusIs(absl::StatusCode::kNotFound));
  EXPECT_EQ(ExitCodeFor(ExpandAnimationPaths({}).status()), kExitUsageError);
}

}  // namespace
}  // namespace gallop::client
