// Draco decode and encode of the 48-frame horse-gallop animation (8431 vertices, 16843
// triangles; Sumner & Popovic 2004), one bitstream per frame, in ms per animation. Arguments are
// position quantization bits (0 = lossless) and the method (0 = edgebreaker, 1 = sequential); the
// counters give the compressed size and the max position error relative to the mean edge length.
// Data: $GALLOP_DATA_DIR or ../shared/data beside the source tree; skipped when absent.
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/io/draco_frames.h"
#include "core/io/pc2.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

const DeformingMesh* Horse() {
  static const std::optional<DeformingMesh> horse = []() -> std::optional<DeformingMesh> {
    const auto dir = testing::SharedDataDir();
    if (!dir) return std::nullopt;
    auto mesh = ReadObjPc2(*dir / "horse-gallop.obj");
    if (!mesh.ok()) return std::nullopt;
    return *std::move(mesh);
  }();
  return horse ? &*horse : nullptr;
}

double MeanEdgeLength(const DeformingMesh& mesh) {
  const auto frame = mesh.frame(0);
  double sum = 0;
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) {
      sum +=
          (frame.row(mesh.triangles()(t, k)) - frame.row(mesh.triangles()(t, (k + 1) % 3))).norm();
    }
  }
  return sum / (3.0 * mesh.num_triangles());
}

DracoEncodeOptions OptionsOf(const benchmark::State& state) {
  DracoEncodeOptions options;
  options.position_quantization_bits = static_cast<int>(state.range(0));
  options.method = state.range(1) == 0 ? DracoMethod::kEdgebreaker : DracoMethod::kSequential;
  return options;
}

// Frames encoded once per setting, shared by the decode runs.
const std::vector<std::string>& Encoded(const DracoEncodeOptions& options) {
  static std::map<std::pair<int, int>, std::vector<std::string>> cache;
  const auto key =
      std::make_pair(options.position_quantization_bits, static_cast<int>(options.method));
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, *EncodeDracoFrames(*Horse(), options)).first;
  return it->second;
}

void BM_DecodeHorseGallop(benchmark::State& state) {
  const DeformingMesh* horse = Horse();
  if (horse == nullptr) {
    state.SkipWithError("horse-gallop not found: set GALLOP_DATA_DIR or put it in ../shared/data");
    return;
  }
  const std::vector<std::string>& frames = Encoded(OptionsOf(state));
  double max_error = 0;
  for (auto _ : state) {
    auto decoded = DecodeDracoFrames(frames);
    if (!decoded.ok()) {
      state.SkipWithError(std::string(decoded.status().message()).c_str());
      return;
    }
    state.PauseTiming();
    for (size_t i = 0; i < horse->positions().size(); ++i) {
      max_error =
          std::max<double>(max_error, std::abs(decoded->positions()[i] - horse->positions()[i]));
    }
    state.ResumeTiming();
  }
  size_t bytes = 0;
  for (const std::string& f : frames) bytes += f.size();
  state.counters["KB_per_frame"] = bytes / 1024.0 / frames.size();
  state.counters["err_per_edge"] = max_error / MeanEdgeLength(*horse);
  state.counters["frames"] = static_cast<double>(frames.size());
}

void BM_EncodeHorseGallop(benchmark::State& state) {
  const DeformingMesh* horse = Horse();
  if (horse == nullptr) {
    state.SkipWithError("horse-gallop not found: set GALLOP_DATA_DIR or put it in ../shared/data");
    return;
  }
  const DracoEncodeOptions options = OptionsOf(state);
  for (auto _ : state) {
    auto frames = EncodeDracoFrames(*horse, options);
    if (!frames.ok()) {
      state.SkipWithError(std::string(frames.status().message()).c_str());
      return;
    }
    benchmark::DoNotOptimize(frames->data());
  }
}

void Settings(benchmark::internal::Benchmark* b) {
  b->ArgNames({"bits", "sequential"});
  const DracoEncodeOptions defaults;
  b->Args({defaults.position_quantization_bits, defaults.method == DracoMethod::kSequential});
  for (int bits : {0, 14, 16, 20}) {
    if (bits != defaults.position_quantization_bits) b->Args({bits, 0});
  }
  b->Args({0, 1});
  b->Args({20, 1});
  b->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK(BM_DecodeHorseGallop)->Apply(Settings);
BENCHMARK(BM_EncodeHorseGallop)->Apply(Settings);

}  // namespace
}  // namespace gallop

BENCHMARK_MAIN();
