// Benchmarks of the analysis stages (docs/method.md, strain to evolving graph).
// - Horse*: horse-gallop (16843 triangles x 48 frames, the thesis' Horse_1, 2.8 s in Matlab for
//   the spatio-temporal segmentation) from the shared data folder; skipped when it is absent.
//   HorsePipeline = both strain fields + adjacency + spatio-temporal segmentation + evolving graph.
// - Temporal1500x1200: temporal segmentation including the Gram and Ds matrices of a synthetic
//   1500-frame x 1200-triangle strain sequence (deterministic).
// Run: analysis_bench --benchmark_filter=... (Release build; wall-clock times, OpenMP threads).
#include <benchmark/benchmark.h>

#include <optional>
#include <random>
#include <string>

#include "core/analysis/evolving_graph.h"
#include "core/analysis/spatiotemporal_segmentation.h"
#include "core/analysis/strain.h"
#include "core/analysis/temporal_segmentation.h"
#include "core/io/read_any.h"
#include "core/mesh_topology.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

// Loaded once; nullptr (and `error` set) when the data is missing or unreadable.
const DeformingMesh* Horse(std::string* error) {
  static const std::optional<DeformingMesh> mesh = []() -> std::optional<DeformingMesh> {
    const auto dir = testing::SharedDataDir();
    if (!dir) return std::nullopt;
    absl::StatusOr<DeformingMesh> m = ReadDeformingMesh(*dir / "horse-gallop.obj");
    if (!m.ok()) return std::nullopt;
    return *std::move(m);
  }();
  if (!mesh) {
    *error =
        "horse-gallop not found or unreadable: set GALLOP_DATA_DIR or put the shared data in "
        "../shared/data";
    return nullptr;
  }
  return &*mesh;
}

StrainOptions PreviousPose() {
  StrainOptions o;
  o.reference = ReferencePose::kPrevious;
  return o;
}

#define GALLOP_HORSE_OR_SKIP(state, var)          \
  std::string horse_error;                        \
  const DeformingMesh* var = Horse(&horse_error); \
  if (var == nullptr) {                           \
    state.SkipWithError(horse_error.c_str());     \
    return;                                       \
  }

void BM_HorsePipeline(benchmark::State& state) {
  GALLOP_HORSE_OR_SKIP(state, mesh);
  for (auto _ : state) {
    const StrainField rest = ComputeStrain(*mesh);
    const StrainField previous = ComputeStrain(*mesh, PreviousPose());
    const TriangleAdjacency adjacency = BuildTriangleAdjacency(mesh->triangles());
    const SpatioTemporalSegmentation st = SegmentSpatioTemporally(previous, adjacency);
    const EvolvingGraph eg = BuildEvolvingGraph(st, adjacency);
    benchmark::DoNotOptimize(rest.sigma);
    benchmark::DoNotOptimize(eg.key_frames.data());
    state.counters["segments"] = static_cast<double>(st.segments.size());
    state.counters["key_frames"] = static_cast<double>(eg.key_frames.size());
  }
}
BENCHMARK(BM_HorsePipeline)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_HorseStrainRest(benchmark::State& state) {
  GALLOP_HORSE_OR_SKIP(state, mesh);
  for (auto _ : state) benchmark::DoNotOptimize(ComputeStrain(*mesh).sigma);
}
BENCHMARK(BM_HorseStrainRest)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_HorseStrainPrevious(benchmark::State& state) {
  GALLOP_HORSE_OR_SKIP(state, mesh);
  for (auto _ : state) benchmark::DoNotOptimize(ComputeStrain(*mesh, PreviousPose()).sigma);
}
BENCHMARK(BM_HorseStrainPrevious)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_HorseAdjacency(benchmark::State& state) {
  GALLOP_HORSE_OR_SKIP(state, mesh);
  for (auto _ : state) {
    benchmark::DoNotOptimize(BuildTriangleAdjacency(mesh->triangles()).neighbors.data());
  }
}
BENCHMARK(BM_HorseAdjacency)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_HorseSpatioTemporal(benchmark::State& state) {
  GALLOP_HORSE_OR_SKIP(state, mesh);
  const StrainField previous = ComputeStrain(*mesh, PreviousPose());
  const TriangleAdjacency adjacency = BuildTriangleAdjacency(mesh->triangles());
  for (auto _ : state) {
    benchmark::DoNotOptimize(SegmentSpatioTemporally(previous, adjacency).segments.data());
  }
}
BENCHMARK(BM_HorseSpatioTemporal)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_HorseEvolvingGraph(benchmark::State& state) {
  GALLOP_HORSE_OR_SKIP(state, mesh);
  const StrainField previous = ComputeStrain(*mesh, PreviousPose());
  const TriangleAdjacency adjacency = BuildTriangleAdjacency(mesh->triangles());
  const SpatioTemporalSegmentation st = SegmentSpatioTemporally(previous, adjacency);
  for (auto _ : state) {
    benchmark::DoNotOptimize(BuildEvolvingGraph(st, adjacency).key_frames.data());
  }
}
BENCHMARK(BM_HorseEvolvingGraph)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_HorseTemporal(benchmark::State& state) {
  GALLOP_HORSE_OR_SKIP(state, mesh);
  const StrainField rest = ComputeStrain(*mesh);
  for (auto _ : state) benchmark::DoNotOptimize(SegmentTemporally(rest).boundaries.data());
}
BENCHMARK(BM_HorseTemporal)->Unit(benchmark::kMillisecond)->UseRealTime();

// 1500 frames drifting through 12 random key poses (linear blends between them, held in
// between), plus noise: strains in [0, 1) like a normalized field. Seeded.
StrainField SyntheticSequence(int frames, int triangles) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<float> unit(0, 1);
  std::normal_distribution<float> noise(0, 0.02f);
  const int num_poses = 12;
  VoxelMatrix poses(num_poses, triangles);
  for (Eigen::Index k = 0; k < poses.size(); ++k) poses.data()[k] = unit(rng);
  StrainField field;
  field.normalized.resize(frames, triangles);
  const double per_pose = static_cast<double>(frames - 1) / (num_poses - 1);
  for (int p = 0; p < frames; ++p) {
    const double x = p / per_pose;
    const int k = std::min(static_cast<int>(x), num_poses - 2);
    // Hold the first 60 % of each interval, then blend to the next pose.
    const double t = std::clamp((x - k - 0.6) / 0.4, 0.0, 1.0);
    for (int i = 0; i < triangles; ++i) {
      const float v = static_cast<float>((1 - t) * poses(k, i) + t * poses(k + 1, i)) + noise(rng);
      field.normalized(p, i) = std::clamp(v, 0.0f, 0.999f);
    }
  }
  return field;
}

void BM_Temporal1500x1200(benchmark::State& state) {
  const StrainField field = SyntheticSequence(1500, 1200);
  for (auto _ : state) {
    const TemporalSegmentation ts = SegmentTemporally(field);
    benchmark::DoNotOptimize(ts.boundaries.data());
    state.counters["segments"] = ts.num_segments();
  }
}
BENCHMARK(BM_Temporal1500x1200)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Ds1500x1200(benchmark::State& state) {
  const StrainField field = SyntheticSequence(1500, 1200);
  for (auto _ : state) {
    benchmark::DoNotOptimize(WithinSegmentDissimilarity(field.normalized).data());
  }
}
BENCHMARK(BM_Ds1500x1200)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace gallop

BENCHMARK_MAIN();
