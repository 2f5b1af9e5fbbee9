#include "client/analysis_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <vector>

#include "core/analysis_pipeline.h"
#include "core/synthetic/tube.h"

namespace gallop::client {
namespace {

using ::testing::HasSubstr;

// One analysis of the Figure 5-20 tube shared by the tests (it is deterministic).
const Analysis& Figure520Analysis() {
  static const Analysis* analysis = new Analysis(AnalyzeMesh(synthetic::Figure520Tube()));
  return *analysis;
}

int CountKind(const nlohmann::ordered_json& nodes, const std::string& kind) {
  int n = 0;
  for (const auto& node : nodes) n += node["kind"] == kind;
  return n;
}

// Thesis Figure 5-20(a): still, bending, held, unbending, still. With previous-pose strains the
// evolving graph alternates between the whole tube as one rigid node and a deformed joint band
// between two rigid ends (edges band-end, band-end; the ends do not touch). The band's footprint
// may enclose a few triangles that never reach tau_s (near the bend's neutral line); they form
// specks of rigid nodes that touch only the band.
TEST(AnalysisReportTest, Figure520TubeGivesStillBendHoldUnbendStillGraphs) {
  const nlohmann::ordered_json j = AnalysisToJson(Figure520Analysis(), {"tube520", 12.5});
  ASSERT_EQ(j["key_frames"].size(), 5u) << j["key_frames"].dump();
  const int triangles = j["triangles"];
  for (int k = 0; k < 5; ++k) {
    const auto& kf = j["key_frames"][k];
    const auto& nodes = kf["nodes"];
    int total = 0;
    for (const auto& node : nodes) total += node["size"].get<int>();
    EXPECT_EQ(total, triangles) << "key frame " << k;
    if (k % 2 == 0) {
      ASSERT_EQ(nodes.size(), 1u) << "key frame " << k << ": " << kf.dump();
      EXPECT_EQ(nodes[0]["kind"], "rigid");
      EXPECT_TRUE(kf["edges"].empty());
      continue;
    }
    ASSERT_GE(nodes.size(), 3u) << "key frame " << k << ": " << kf.dump();
    EXPECT_EQ(nodes[0]["kind"], "deformed");
    EXPECT_EQ(CountKind(nodes, "deformed"), 1) << kf.dump();
    std::vector<int> ends;
    for (size_t n = 1; n < nodes.size(); ++n) {
      const int size = nodes[n]["size"];
      if (size >= triangles * 3 / 10) {
        ends.push_back(static_cast<int>(n));
      } else {
        EXPECT_LE(size, triangles / 100) << "key frame " << k << " node " << n;
      }
    }
    ASSERT_EQ(ends.size(), 2u) << kf.dump();
    // A star around the band: the ends and the specks touch the band and nothing else.
    EXPECT_EQ(kf["edges"].size(), nodes.size() - 1) << kf.dump();
    for (const auto& edge : kf["edges"]) EXPECT_EQ(edge[0], 0) << kf.dump();
  }
  // The key frames tile the animation and the motions sit where the schedule puts them:
  // bending over frames 10-25, unbending over 35-50.
  EXPECT_EQ(j["key_frames"][0]["first_frame"], 0);
  EXPECT_EQ(j["key_frames"][4]["last_frame"], 59);
  for (int k = 1; k < 5; ++k) {
    EXPECT_EQ(j["key_frames"][k]["first_frame"].get<int>(),
              j["key_frames"][k - 1]["last_frame"].get<int>() + 1);
  }
  const int bend_first = j["key_frames"][1]["first_frame"];
  const int bend_last = j["key_frames"][1]["last_frame"];
  const int unbend_first = j["key_frames"][3]["first_frame"];
  const int unbend_last = j["key_frames"][3]["last_frame"];
  EXPECT_GE(bend_first, 10);
  EXPECT_LE(bend_first, 12);
  EXPECT_GE(bend_last, 24);
  EXPECT_LE(bend_last, 26);
  EXPECT_GE(unbend_first, 35);
  EXPECT_LE(unbend_first, 37);
  EXPECT_GE(unbend_last, 49);
  EXPECT_LE(unbend_last, 51);
}

// With the hole-filling extension the band absorbs those specks and the graphs are exactly the
// thesis' drawing: one rigid node, or a deformed band joined to two rigid ends.
TEST(AnalysisReportTest, Figure520TubeWithFilledHolesGivesTheThesisGraphsExactly) {
  AnalysisOptions options;
  options.spatiotemporal.fill_holes_fraction = 0.01;
  const nlohmann::ordered_json j =
      AnalysisToJson(AnalyzeMesh(synthetic::Figure520Tube(), options), {"tube520", 0});
  ASSERT_EQ(j["key_frames"].size(), 5u) << j["key_frames"].dump();
  EXPECT_GT(j["spatiotemporal"]["filled_triangles"].get<int>(), 0);
  EXPECT_EQ(j["options"]["fill_holes_fraction"], 0.01);
  for (int k = 0; k < 5; ++k) {
    const auto& kf = j["key_frames"][k];
    if (k % 2 == 0) {
      EXPECT_EQ(kf["nodes"].size(), 1u) << kf.dump();
      continue;
    }
    ASSERT_EQ(kf["nodes"].size(), 3u) << kf.dump();
    EXPECT_EQ(kf["nodes"][0]["kind"], "deformed");
    EXPECT_EQ(kf["nodes"][1]["kind"], "rigid");
    EXPECT_EQ(kf["nodes"][2]["kind"], "rigid");
    EXPECT_EQ(kf["edges"], nlohmann::ordered_json::parse("[[0,1],[0,2]]"));
  }
}

TEST(AnalysisReportTest, JsonMirrorsTheAnalysisFieldForField) {
  const Analysis& a = Figure520Analysis();
  const nlohmann::ordered_json j = AnalysisToJson(a, {"tube520", 12.5});
  EXPECT_EQ(j["source"], "tube520");
  EXPECT_EQ(j["frames"], 60);
  EXPECT_EQ(j["vertices"], a.vertices);
  EXPECT_EQ(j["triangles"], a.triangles);
  EXPECT_EQ(j["degenerate_triangles"], a.degenerate_triangles);

  ASSERT_EQ(j["temporal_segments"].size(), a.temporal.boundaries.size());
  int expected_first = 0;
  for (size_t k = 0; k < a.temporal.boundaries.size(); ++k) {
    const auto& s = j["temporal_segments"][k];
    EXPECT_EQ(s["first"], expected_first);
    EXPECT_GE(s["last"].get<int>(), s["first"].get<int>());
    EXPECT_DOUBLE_EQ(s["ds"].get<double>(), a.temporal.segment_ds[k]);
    expected_first = s["last"].get<int>() + 1;
  }
  EXPECT_EQ(expected_first, 60);

  ASSERT_EQ(j["spatiotemporal_segments"].size(), a.spatiotemporal.segments.size());
  for (size_t k = 0; k < a.spatiotemporal.segments.size(); ++k) {
    const auto& s = j["spatiotemporal_segments"][k];
    EXPECT_EQ(s["first_frame"], a.spatiotemporal.segments[k].first_frame);
    EXPECT_EQ(s["last_frame"], a.spatiotemporal.segments[k].last_frame);
    EXPECT_EQ(s["triangles"], a.spatiotemporal.segments[k].triangles.size());
    EXPECT_EQ(s["voxels"], a.spatiotemporal.segments[k].deformed_voxels);
  }

  EXPECT_DOUBLE_EQ(j["timings_ms"]["read"].get<double>(), 12.5);
  EXPECT_DOUBLE_EQ(j["timings_ms"]["total"].get<double>(), 12.5 + a.timings.total_ms());
  EXPECT_EQ(j["options"]["theta1"], 0.6);
  EXPECT_EQ(j["options"]["theta2"], 0.02);
  EXPECT_EQ(j["options"]["tau_s"], 0.5);
  EXPECT_EQ(j["options"]["min_segment_voxels"], 0);
  EXPECT_EQ(j["options"]["rest_frame"], 0);
  EXPECT_EQ(j["options"]["normalization"], "gaussian");
}

TEST(AnalysisReportTest, TextNamesEverySectionAndTheKeyFrames) {
  const std::string text = FormatAnalysisText(Figure520Analysis(), {"tube520", 1.0});
  EXPECT_THAT(text, HasSubstr("tube520"));
  EXPECT_THAT(text, HasSubstr("60 frames"));
  EXPECT_THAT(text, HasSubstr("Temporal segmentation"));
  EXPECT_THAT(text, HasSubstr("Spatio-temporal segmentation"));
  EXPECT_THAT(text, HasSubstr("Evolving graph: 5 key frames"));
  EXPECT_THAT(text, HasSubstr("Timings (ms): read 1.0"));
}

TEST(AnalysisReportTest, TinySegmentsAreThoseWithSmallFootprints) {
  SpatioTemporalSegmentation s;
  s.num_triangles = 10000;  // tiny: fewer than 10 triangles
  s.segments.resize(3);
  s.segments[0].triangles.resize(9);
  s.segments[1].triangles.resize(10);
  s.segments[2].triangles.resize(1);
  EXPECT_EQ(TinySegmentFootprint(10000), 10);
  EXPECT_EQ(TinySegmentFootprint(100), 4);
  EXPECT_EQ(CountTinySegments(s), 2);
}

}  // namespace
}  // namespace gallop::client
