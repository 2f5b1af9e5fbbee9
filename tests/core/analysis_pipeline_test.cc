#include "core/analysis_pipeline.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/mesh_topology.h"
#include "core/synthetic/tube.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

using ::testing::ElementsAre;
using ::testing::HasSubstr;

const DeformingMesh& Tube() {
  static const DeformingMesh* tube = new DeformingMesh(synthetic::Figure522Tube());
  return *tube;
}

AnalysisOptions NonDefaultOptions() {
  AnalysisOptions options;
  options.strain.rest_frame = 3;
  options.strain.reference = ReferencePose::kPrevious;  // must be overridden per stage
  options.temporal.theta1 = 0.5;
  options.spatiotemporal.tau_s = 0.4;
  options.spatiotemporal.min_segment_voxels = 5;
  return options;
}

// The oracle: the stages called by hand as docs/method.md describes them (rest pose for the
// temporal stage, previous pose for the spatio-temporal one).
TEST(AnalysisPipelineTest, ChainsTheStagesWithTheReferencePoseEachOneNeeds) {
  const AnalysisOptions options = NonDefaultOptions();
  const Analysis analysis = AnalyzeMesh(Tube(), options);

  StrainOptions rest = options.strain;
  rest.reference = ReferencePose::kRest;
  StrainOptions previous = options.strain;
  previous.reference = ReferencePose::kPrevious;
  const StrainField rest_strain = ComputeStrain(Tube(), rest);
  const StrainField previous_strain = ComputeStrain(Tube(), previous);
  const TemporalSegmentation temporal = SegmentTemporally(rest_strain, options.temporal);
  const TriangleAdjacency adjacency = BuildTriangleAdjacency(Tube().triangles());
  const SpatioTemporalSegmentation st =
      SegmentSpatioTemporally(previous_strain, adjacency, options.spatiotemporal);
  const EvolvingGraph graph = BuildEvolvingGraph(st, adjacency);

  EXPECT_EQ(analysis.frames, Tube().num_frames());
  EXPECT_EQ(analysis.triangles, Tube().num_triangles());
  EXPECT_EQ(analysis.vertices, Tube().num_vertices());
  EXPECT_EQ(analysis.temporal.boundaries, temporal.boundaries);
  EXPECT_EQ(analysis.temporal.segment_ds, temporal.segment_ds);
  EXPECT_TRUE(analysis.temporal.ds.isApprox(temporal.ds));
  EXPECT_DOUBLE_EQ(analysis.rest_sigma, rest_strain.sigma);
  EXPECT_DOUBLE_EQ(analysis.previous_sigma, previous_strain.sigma);
  ASSERT_EQ(analysis.spatiotemporal.segments.size(), st.segments.size());
  for (size_t k = 0; k < st.segments.size(); ++k) {
    EXPECT_EQ(analysis.spatiotemporal.segments[k].triangles, st.segments[k].triangles);
    EXPECT_EQ(analysis.spatiotemporal.segments[k].first_frame, st.segments[k].first_frame);
    EXPECT_EQ(analysis.spatiotemporal.segments[k].last_frame, st.segments[k].last_frame);
  }
  EXPECT_EQ(analysis.spatiotemporal.dropped_components, st.dropped_components);
  ASSERT_EQ(analysis.graph.key_frames.size(), graph.key_frames.size());
  for (size_t k = 0; k < graph.key_frames.size(); ++k) {
    EXPECT_EQ(analysis.graph.key_frames[k].first_frame, graph.key_frames[k].first_frame);
    EXPECT_EQ(analysis.graph.key_frames[k].graph, graph.key_frames[k].graph);
  }
  EXPECT_EQ(analysis.options.temporal.theta1, 0.5);
  EXPECT_EQ(analysis.options.spatiotemporal.min_segment_voxels, 5);
}

// The extension segment_reference = kRest: the spatio-temporal stage segments the very field the
// temporal stage used, and no previous-pose field is computed.
TEST(AnalysisPipelineTest, RestSegmentReferenceSegmentsTheRestPoseField) {
  AnalysisOptions options = NonDefaultOptions();
  options.segment_reference = ReferencePose::kRest;
  const Analysis analysis = AnalyzeMesh(Tube(), options);

  StrainOptions rest = options.strain;
  rest.reference = ReferencePose::kRest;
  const StrainField rest_strain = ComputeStrain(Tube(), rest);
  const TriangleAdjacency adjacency = BuildTriangleAdjacency(Tube().triangles());
  const SpatioTemporalSegmentation st =
      SegmentSpatioTemporally(rest_strain, adjacency, options.spatiotemporal);
  EXPECT_EQ(analysis.previous_sigma, 0);
  EXPECT_EQ(analysis.spatiotemporal.deformed_voxels, st.deformed_voxels);
  ASSERT_EQ(analysis.spatiotemporal.segments.size(), st.segments.size());
  for (size_t k = 0; k < st.segments.size(); ++k) {
    EXPECT_EQ(analysis.spatiotemporal.segments[k].triangles, st.segments[k].triangles);
    EXPECT_EQ(analysis.spatiotemporal.segments[k].first_frame, st.segments[k].first_frame);
    EXPECT_EQ(analysis.spatiotemporal.segments[k].last_frame, st.segments[k].last_frame);
  }
}

// Why the extension exists: a joint that bends over frames 0-10 and then holds still is
// deformed (against the rest pose) in every held frame, while previous-pose strain reads the held
// frames as rigid.
TEST(AnalysisPipelineTest, RestSegmentReferenceKeepsAHeldBendDeformed) {
  synthetic::TubeOptions tube;
  tube.num_frames = 30;
  synthetic::TubeJoint joint;
  joint.schedule = {{0, 0}, {10, 60}};
  tube.joints = {joint};
  const absl::StatusOr<DeformingMesh> mesh = synthetic::MakeTube(tube);
  ASSERT_THAT(mesh, IsOk());
  AnalysisOptions rest;
  rest.segment_reference = ReferencePose::kRest;
  const Analysis held = AnalyzeMesh(*mesh, rest);
  const Analysis moving = AnalyzeMesh(*mesh, AnalysisOptions{});
  auto last_deformed_frame = [](const Analysis& a) {
    int last = -1;
    for (const SpatioTemporalSegment& s : a.spatiotemporal.segments) {
      last = std::max(last, s.last_frame);
    }
    return last;
  };
  EXPECT_EQ(last_deformed_frame(held), 29);
  EXPECT_LE(last_deformed_frame(moving), 10);
}

TEST(AnalysisPipelineTest, ReportsEveryStageInOrderAndTimesThem) {
  std::vector<std::string> stages;
  const Analysis analysis = AnalyzeMesh(Tube(), {}, [&](std::string_view stage, double ms) {
    EXPECT_GE(ms, 0.0);
    stages.emplace_back(stage);
  });
  EXPECT_THAT(stages, ElementsAre("strain (rest pose)", "temporal", "strain (previous pose)",
                                  "adjacency", "spatiotemporal", "graph"));
  EXPECT_GE(analysis.timings.strain_ms, 0.0);
  EXPECT_DOUBLE_EQ(analysis.timings.total_ms(),
                   analysis.timings.strain_ms + analysis.timings.temporal_ms +
                       analysis.timings.adjacency_ms + analysis.timings.spatiotemporal_ms +
                       analysis.timings.graph_ms);
}

TEST(AnalysisPipelineTest, SameInputGivesTheSameResult) {
  const Analysis a = AnalyzeMesh(Tube());
  const Analysis b = AnalyzeMesh(Tube());
  EXPECT_EQ(a.temporal.boundaries, b.temporal.boundaries);
  ASSERT_EQ(a.graph.key_frames.size(), b.graph.key_frames.size());
  for (size_t k = 0; k < a.graph.key_frames.size(); ++k) {
    EXPECT_EQ(a.graph.key_frames[k].graph, b.graph.key_frames[k].graph);
    EXPECT_EQ(a.graph.key_frames[k].node_of_triangle, b.graph.key_frames[k].node_of_triangle);
  }
}

TEST(AnalysisPipelineTest, LagInSecondsReadsTheFrameRate) {
  AnalysisOptions seconds;
  seconds.previous_lag_seconds = 0.1;
  seconds.frame_rate = 30;
  AnalysisOptions frames;
  frames.strain.previous_lag = 3;
  const Analysis a = AnalyzeMesh(Tube(), seconds);
  const Analysis b = AnalyzeMesh(Tube(), frames);
  EXPECT_DOUBLE_EQ(a.previous_lag_frames, 3);
  EXPECT_DOUBLE_EQ(a.previous_sigma, b.previous_sigma);
  EXPECT_EQ(a.spatiotemporal.segments.size(), b.spatiotemporal.segments.size());
  EXPECT_EQ(a.graph.key_frames.size(), b.graph.key_frames.size());
  // Against the lag of one frame the strains (hence their Gaussian width) differ.
  EXPECT_NE(a.previous_sigma, AnalyzeMesh(Tube()).previous_sigma);
}

TEST(AnalysisPipelineTest, MinSegmentSecondsIsASizeIndependentOfTheClipLength) {
  // Segments under 0.05 triangle-seconds per triangle at 10 fps over M frames are those under
  // a share 0.05 * 10 / M of the voxels.
  AnalysisOptions seconds;
  seconds.min_segment_seconds = 0.05;
  seconds.frame_rate = 10;
  AnalysisOptions fraction;
  fraction.spatiotemporal.min_segment_fraction = 0.05 * 10 / Tube().num_frames();
  const Analysis a = AnalyzeMesh(Tube(), seconds);
  const Analysis b = AnalyzeMesh(Tube(), fraction);
  EXPECT_GT(a.spatiotemporal.dropped_components, 0);
  EXPECT_EQ(a.spatiotemporal.dropped_components, b.spatiotemporal.dropped_components);
  EXPECT_EQ(a.spatiotemporal.segments.size(), b.spatiotemporal.segments.size());
  EXPECT_LT(a.spatiotemporal.segments.size(), AnalyzeMesh(Tube()).spatiotemporal.segments.size());
}

struct InvalidOptionsCase {
  const char* name;
  void (*mutate)(AnalysisOptions&);
  const char* message;
};

TEST(AnalysisPipelineTest, ValidationRejectsEachOutOfRangeOption) {
  const InvalidOptionsCase cases[] = {
      {"negative rest frame", [](AnalysisOptions& o) { o.strain.rest_frame = -1; }, "rest_frame"},
      {"rest frame past the end", [](AnalysisOptions& o) { o.strain.rest_frame = 10; },
       "rest_frame = 10"},
      {"negative degenerate ratio", [](AnalysisOptions& o) { o.strain.degenerate_area_ratio = -1; },
       "degenerate_area_ratio"},
      {"theta1 above 1", [](AnalysisOptions& o) { o.temporal.theta1 = 1.5; }, "theta1"},
      {"theta2 below 0", [](AnalysisOptions& o) { o.temporal.theta2 = -0.1; }, "theta2"},
      {"tau_s above 1", [](AnalysisOptions& o) { o.spatiotemporal.tau_s = 2; }, "tau_s"},
      {"negative min voxels", [](AnalysisOptions& o) { o.spatiotemporal.min_segment_voxels = -3; },
       "min_segment_voxels"},
      {"fill fraction of 1", [](AnalysisOptions& o) { o.spatiotemporal.fill_holes_fraction = 1; },
       "fill_holes_fraction"},
      {"negative fill fraction",
       [](AnalysisOptions& o) { o.spatiotemporal.fill_holes_fraction = -0.5; },
       "fill_holes_fraction"},
      {"zero lag", [](AnalysisOptions& o) { o.strain.previous_lag = 0; }, "previous_lag"},
      {"negative lag seconds", [](AnalysisOptions& o) { o.previous_lag_seconds = -1; },
       "previous_lag_seconds"},
      {"negative min segment seconds", [](AnalysisOptions& o) { o.min_segment_seconds = -1; },
       "min_segment_seconds"},
      {"zero frame rate", [](AnalysisOptions& o) { o.frame_rate = 0; }, "frame_rate"},
      {"negative noise sigma factor", [](AnalysisOptions& o) { o.strain.noise_sigma_factor = -1; },
       "noise_sigma_factor"},
      {"infinite noise sigma factor",
       [](AnalysisOptions& o) { o.strain.noise_sigma_factor = INFINITY; }, "noise_sigma_factor"},
  };
  for (const InvalidOptionsCase& c : cases) {
    AnalysisOptions options;
    c.mutate(options);
    const absl::Status status = ValidateAnalysisOptions(options, 10);
    EXPECT_THAT(status, StatusIs(absl::StatusCode::kOutOfRange)) << c.name;
    EXPECT_THAT(status.message(), HasSubstr(c.message)) << c.name;
  }
  EXPECT_THAT(ValidateAnalysisOptions({}, 10), IsOk());
  AnalysisOptions last;
  last.strain.rest_frame = 9;
  EXPECT_THAT(ValidateAnalysisOptions(last, 10), IsOk());
}

}  // namespace
}  // namespace gallop
