// Method presets and their textual form. See method.h.
#include "core/method.h"

#include <cmath>
#include <functional>
#include <optional>
#include <type_traits>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace gallop {
namespace {

// absl here predates std::string_view interoperability.
absl::string_view Sv(std::string_view s) { return absl::string_view(s.data(), s.size()); }

// One settable field: its printed value and its parser.
struct Field {
  std::string key;
  std::function<std::string(const MethodOptions&)> get;
  // Returns what was expected when `value` does not parse.
  std::function<std::string(std::string_view value, MethodOptions*)> set;
  // When the printed value equals this, DescribeMethod leaves the field out: keys added after
  // servers stored their description must not change the stored text of the methods that do
  // not use them (a changed text makes a server redo every stored analysis).
  std::optional<std::string> described_unless;
};

// A field reached through `ref`, a generic lambda returning a reference to it (const or not).
template <typename Ref>
Field ValueField(std::string key, Ref ref) {
  Field f;
  f.key = std::move(key);
  f.get = [ref](const MethodOptions& m) -> std::string {
    using T = std::remove_cvref_t<decltype(ref(m))>;
    if constexpr (std::is_same_v<T, bool>) {
      return ref(m) ? "true" : "false";
    } else {
      return absl::StrCat(ref(m));
    }
  };
  f.set = [ref](std::string_view value, MethodOptions* m) -> std::string {
    using T = std::remove_cvref_t<decltype(ref(*m))>;
    if constexpr (std::is_same_v<T, bool>) {
      bool b = false;
      if (!absl::SimpleAtob(Sv(value), &b)) return "true or false";
      ref(*m) = b;
    } else if constexpr (std::is_floating_point_v<T>) {
      double d = 0;
      if (!absl::SimpleAtod(Sv(value), &d) || !std::isfinite(d)) return "a finite number";
      ref(*m) = static_cast<T>(d);
    } else {
      int64_t i = 0;
      if (!absl::SimpleAtoi(Sv(value), &i)) return "an integer";
      ref(*m) = static_cast<T>(i);
    }
    return "";
  };
  return f;
}

// `f`, left out of DescribeMethod while its printed value is `value`.
Field Undescribed(Field f, std::string value) {
  f.described_unless = std::move(value);
  return f;
}

// An enum field with its names.
template <typename Ref, typename E>
Field EnumField(std::string key, Ref ref, std::vector<std::pair<std::string, E>> names) {
  Field f;
  f.key = std::move(key);
  f.get = [ref, names](const MethodOptions& m) -> std::string {
    for (const auto& [name, e] : names) {
      if (ref(m) == e) return name;
    }
    return "?";
  };
  f.set = [ref, names](std::string_view value, MethodOptions* m) -> std::string {
    const std::string lower = absl::AsciiStrToLower(Sv(value));
    std::vector<std::string> known;
    for (const auto& [name, e] : names) {
      if (lower == name) {
        ref(*m) = e;
        return "";
      }
      known.push_back(name);
    }
    return absl::StrJoin(known, ", ");
  };
  return f;
}

const std::vector<Field>& Fields() {
  static const std::vector<Field>* fields = new std::vector<Field>{
      // Analysis (AnalysisOptions).
      ValueField(
          "rest_frame", [](auto& m) -> auto& { return m.analysis.strain.rest_frame; }),
      EnumField(
          "rest_pose", [](auto& m) -> auto& { return m.analysis.strain.rest_pose; },
          std::vector<std::pair<std::string, RestPose>>{{"frame", RestPose::kFrame},
                                                        {"mean", RestPose::kMeanMetric},
                                                        {"closest", RestPose::kClosestToMean}}),
      ValueField(
          "degenerate_ratio",
          [](auto& m) -> auto& { return m.analysis.strain.degenerate_area_ratio; }),
      EnumField(
          "normalization", [](auto& m) -> auto& { return m.analysis.strain.normalization; },
          std::vector<std::pair<std::string, StrainNormalization>>{
              {"gaussian", StrainNormalization::kGaussian},
              {"thesis", StrainNormalization::kThesisPrinted},
              {"none", StrainNormalization::kNone}}),
      EnumField(
          "segment_reference", [](auto& m) -> auto& { return m.analysis.segment_reference; },
          std::vector<std::pair<std::string, ReferencePose>>{{"previous", ReferencePose::kPrevious},
                                                             {"rest", ReferencePose::kRest}}),
      ValueField(
          "previous_lag", [](auto& m) -> auto& { return m.analysis.strain.previous_lag; }),
      ValueField(
          "previous_lag_seconds", [](auto& m) -> auto& { return m.analysis.previous_lag_seconds; }),
      ValueField(
          "surface_smoothing",
          [](auto& m) -> auto& { return m.analysis.strain.surface_smoothing_iterations; }),
      Undescribed(ValueField(
                      "smoothing_edge",
                      [](auto& m) -> auto& { return m.analysis.strain.surface_smoothing_edge; }),
                  "0"),
      ValueField(
          "temporal_smoothing",
          [](auto& m) -> auto& { return m.analysis.strain.temporal_smoothing_frames; }),
      ValueField(
          "auto_smoothing_noise",
          [](auto& m) -> auto& { return m.analysis.strain.auto_smoothing_noise; }),
      ValueField(
          "noise_floor", [](auto& m) -> auto& { return m.analysis.strain.noise_floor; }),
      ValueField(
          "noise_sigma_factor",
          [](auto& m) -> auto& { return m.analysis.strain.noise_sigma_factor; }),
      ValueField(
          "theta1", [](auto& m) -> auto& { return m.analysis.temporal.theta1; }),
      ValueField(
          "theta2", [](auto& m) -> auto& { return m.analysis.temporal.theta2; }),
      ValueField(
          "tau_s", [](auto& m) -> auto& { return m.analysis.spatiotemporal.tau_s; }),
      ValueField(
          "min_segment_voxels",
          [](auto& m) -> auto& { return m.analysis.spatiotemporal.min_segment_voxels; }),
      ValueField(
          "fill_holes_fraction",
          [](auto& m) -> auto& { return m.analysis.spatiotemporal.fill_holes_fraction; }),
      ValueField(
          "min_segment_fraction",
          [](auto& m) -> auto& { return m.analysis.spatiotemporal.min_segment_fraction; }),
      ValueField(
          "min_segment_seconds", [](auto& m) -> auto& { return m.analysis.min_segment_seconds; }),
      ValueField(
          "min_footprint_fraction",
          [](auto& m) -> auto& { return m.analysis.spatiotemporal.min_footprint_fraction; }),
      ValueField(
          "hysteresis_ratio",
          [](auto& m) -> auto& { return m.analysis.spatiotemporal.hysteresis_ratio; }),
      ValueField(
          "split_at_temporal_boundaries",
          [](auto& m) -> auto& { return m.analysis.spatiotemporal.split_at_temporal_boundaries; }),
      ValueField(
          "min_key_frame_fraction",
          [](auto& m) -> auto& { return m.analysis.graph.min_key_frame_fraction; }),
      ValueField(
          "local_footprints", [](auto& m) -> auto& { return m.analysis.graph.local_footprints; }),
      ValueField(
          "hole_fraction", [](auto& m) -> auto& { return m.analysis.graph.hole_fraction; }),
      ValueField(
          "merge_isomorphic_key_frames",
          [](auto& m) -> auto& { return m.analysis.graph.merge_isomorphic_key_frames; }),
      ValueField(
          "histograms", [](auto& m) -> auto& { return m.analysis.compute_histograms; }),
      ValueField(
          "histogram_bins", [](auto& m) -> auto& { return m.analysis.histograms.bins; }),
      ValueField(
          "histogram_smoothing",
          [](auto& m) -> auto& { return m.analysis.histograms.surface_smoothing_iterations; }),
      Undescribed(ValueField(
                      "histogram_smoothing_edge", [](auto& m) -> auto& {
                        return m.analysis.histograms.surface_smoothing_edge;
                      }),
                  "0"),
      ValueField(
          "histogram_noise_sigma_factor",
          [](auto& m) -> auto& { return m.analysis.histograms.noise_sigma_factor; }),
      ValueField(
          "histogram_lag_seconds",
          [](auto& m) -> auto& { return m.analysis.histograms.lag_seconds; }),
      Undescribed(
          ValueField(
              "histogram_sigma", [](auto& m) -> auto& { return m.analysis.histograms.sigma; }),
          "0"),
      // Cluster model (MotionModelOptions).
      ValueField(
          "num_clusters", [](auto& m) -> auto& { return m.model.num_clusters; }),
      ValueField(
          "pca_variance", [](auto& m) -> auto& { return m.model.pca_variance; }),
      ValueField(
          "pca_components", [](auto& m) -> auto& { return m.model.pca_components; }),
      ValueField(
          "max_prototypes", [](auto& m) -> auto& { return m.model.max_prototypes; }),
      ValueField(
          "kmeans_restarts", [](auto& m) -> auto& { return m.model.kmeans_restarts; }),
      ValueField(
          "kmeans_max_iterations", [](auto& m) -> auto& { return m.model.kmeans_max_iterations; }),
      ValueField(
          "seed", [](auto& m) -> auto& { return m.model.seed; }),
      ValueField(
          "gap_beta", [](auto& m) -> auto& { return m.model.gap_beta; }),
      ValueField(
          "distinct_prototypes", [](auto& m) -> auto& { return m.model.distinct_prototypes; }),
      Undescribed(ValueField(
                      "frame_codes", [](auto& m) -> auto& { return m.model.frame_codes; }),
                  "0"),
      Undescribed(
          ValueField(
              "frame_code_gap_beta", [](auto& m) -> auto& { return m.model.frame_code_gap_beta; }),
          "0.08"),
      Undescribed(ValueField(
                      "frame_code_step_seconds",
                      [](auto& m) -> auto& { return m.model.frame_code_step_seconds; }),
                  "0"),
      // Graph edit distance (GedOptions).
      EnumField(
          "ged_mode", [](auto& m) -> auto& { return m.model.ged.mode; },
          std::vector<std::pair<std::string, GedMode>>{{"auto", GedMode::kAuto},
                                                       {"exact", GedMode::kExact},
                                                       {"beam", GedMode::kBeam},
                                                       {"bipartite", GedMode::kBipartite}}),
      ValueField(
          "exact_max_nodes", [](auto& m) -> auto& { return m.model.ged.exact_max_nodes; }),
      ValueField(
          "beam_width", [](auto& m) -> auto& { return m.model.ged.beam_width; }),
      ValueField(
          "node_kind_cost", [](auto& m) -> auto& { return m.model.ged.node_kind_cost; }),
      // Scoring.
      ValueField(
          "histogram_weight", [](auto& m) -> auto& { return m.histogram_weight; }),
  };
  return *fields;
}

}  // namespace

MethodOptions ThesisMethod() {
  MethodOptions method;
  method.name = "thesis";
  return method;
}

MethodOptions GraphsMethod() {
  MethodOptions method = ThesisMethod();
  method.name = "graphs";
  // Each departure from the thesis answers a failure of the retrieval benchmark; the reasons are
  // in docs/method.md#where-graphs-departs-from-the-thesis-and-why, the figures in
  // docs/benchmarks.md.
  // Vertex noise of 0.1 % of the diagonal is as large as a coarse mesh's triangles: Taubin
  // smoothing (low-pass, nearly volume preserving, invariant to rigid motion and scale) removes
  // it before strains are taken, while joint bending, smooth over the surface, survives.
  method.analysis.strain.surface_smoothing_iterations = 120;
  // sigma is relative to the clip's own strains, so what smoothing leaves of the noise would
  // still fill still animals with 'deformed' voxels: sigma is at least 2.25 x the estimated noise
  // strain's sigma.
  method.analysis.strain.noise_sigma_factor = 2.25;
  // One frame's previous-pose strain stays below the noise even after smoothing; a pose's strain
  // against the rest pose accumulates far above it.
  method.analysis.segment_reference = ReferencePose::kRest;
  // Specks of a few voxels would become nodes of their own: a segment must hold 0.32 % of the
  // triangles for a second (relative to the mesh, so one value suits 2k and 20k triangles, and
  // not to the clip, whose crops would otherwise keep segments their source drops); rigid islands
  // of up to 1 % of the triangles enclosed by a segment join it.
  method.analysis.min_segment_seconds = 0.0032;
  method.analysis.spatiotemporal.fill_holes_fraction = 0.01;
  // Graphs this small recur (few distinct graphs per library): 8 clusters would lump different
  // poses together. K is capped by the number of prototypes.
  method.model.num_clusters = 48;
  // A crop's or later start's labels differ from its source's where the rest pose moved; a
  // cheaper gap than the thesis' 1/6 of the mean cluster distance lets the local alignment bridge
  // them.
  method.model.gap_beta = 0.08;
  return method;
}

MethodOptions FusedMethod() {
  MethodOptions method = GraphsMethod();
  method.name = "fused";
  // The evolving graph's labels are coarse where a clip differs from its source, per-frame strain
  // histograms are not; the histograms see nothing of which parts move together, which the graphs
  // do. Mixed, each covers the other's misses (docs/method.md#what-fused-adds-and-why).
  // - A stronger surface filter than the graphs' and a previous pose some tenths of a second back
  //   lift the histograms above 0.1 % vertex jitter; frames without a pose a whole lag back get no
  //   histogram, so a short lag leaves a crop more frames.
  // - One histogram width for every clip (strain is dimensionless, so still invariant to rigid
  //   motion and scale) keeps a crop's rows equal to its source's, which a width relative to the
  //   clip's own strains would not; the noise floor still widens it on noisy clips. Narrower
  //   widths rank the synthetic library better but let a body's build outweigh its motion on the
  //   real clips.
  // - More weight on the histograms ranks better and tells bodies apart worse: 0.85 balances them.
  method.analysis.compute_histograms = true;
  method.analysis.histograms.bins = 16;
  method.analysis.histograms.surface_smoothing_iterations = 480;
  method.analysis.histograms.noise_sigma_factor = 2.25;
  method.analysis.histograms.lag_seconds = 0.3;
  method.analysis.histograms.sigma = 1.5;
  method.histogram_weight = 0.85;
  return method;
}

MethodOptions MotionMethod() {
  MethodOptions method = FusedMethod();
  method.name = "motion";
  // The histogram channel by Smith-Waterman over frame codes instead of subsequence DTW
  // (docs/method.md#frame-codes): one local aligner for both channels, so a clip matches the
  // part of the candidate it was cut from on either; settings chosen on the retrieval
  // benchmark's tuning part (docs/benchmarks.md#frame-codes).
  // - One code per 1/30 s rather than per frame: a clip played at another rate (its rate known)
  //   then gives its source's sequence, which Smith-Waterman, unlike DTW, cannot stretch to
  //   (per frame, twice the rate and cropped ranks 0.72 of its sources first, per 1/30 s all).
  //   1/20 s ranks as well and tells bodies apart slightly worse; one code per run of equal
  //   codes as well, and worse.
  // - 32 codes and the graph labels' gap: 16 and 64 codes, half and twice the gap ranked no
  //   better per frame (not tried with the time step).
  method.model.frame_codes = 32;
  method.model.frame_code_gap_beta = 0.08;
  method.model.frame_code_step_seconds = 1.0 / 30;
  return method;
}

absl::StatusOr<MethodOptions> MethodByName(std::string_view name) {
  const std::string lower = absl::AsciiStrToLower(Sv(name));
  if (lower == "thesis") return ThesisMethod();
  if (lower == "default") return DefaultMethod();
  if (lower == "graphs") return GraphsMethod();
  if (lower == "fused") return FusedMethod();
  if (lower == "motion") return MotionMethod();
  return absl::InvalidArgumentError(absl::StrCat(
      "unknown method '", Sv(name), "'; known methods: ", absl::StrJoin(MethodNames(), ", ")));
}

MethodOptions DefaultMethod() { return FusedMethod(); }

std::vector<std::string> MethodNames() {
  return {"default", "fused", "graphs", "motion", "thesis"};
}

absl::Status ValidateMethodScore(const MethodOptions& method) {
  const double w = method.histogram_weight;
  if (!(w >= 0 && w <= 1)) {
    return absl::InvalidArgumentError(absl::StrCat("histogram_weight = ", w, " is outside [0, 1]"));
  }
  if (w > 0 && !method.analysis.compute_histograms) {
    return absl::InvalidArgumentError(absl::StrCat(
        "histogram_weight = ", w, " needs histograms=true (the method computes no histograms)"));
  }
  if (method.model.frame_codes > 0 && !method.analysis.compute_histograms) {
    return absl::InvalidArgumentError(
        absl::StrCat("frame_codes = ", method.model.frame_codes,
                     " needs histograms=true (the codebook is trained on histogram rows)"));
  }
  return absl::OkStatus();
}

double MotionScore(const MethodOptions& method, double rho, double histogram_affinity) {
  return MotionScore(method.histogram_weight, rho, histogram_affinity);
}

double MotionScore(double histogram_weight, double rho, double histogram_affinity) {
  const double w = histogram_weight;
  if (w == 0) return rho;
  return w * histogram_affinity + (1 - w) * rho;
}

std::vector<std::string> MethodOptionKeys() {
  std::vector<std::string> keys;
  for (const Field& f : Fields()) keys.push_back(f.key);
  return keys;
}

absl::Status SetMethodOption(std::string_view key, std::string_view value, MethodOptions* method) {
  for (const Field& f : Fields()) {
    if (f.key != key) continue;
    const std::string expected = f.set(value, method);
    if (!expected.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("method option ", Sv(key), " = '", Sv(value), "': expected ", expected));
    }
    method->name = "custom";
    return absl::OkStatus();
  }
  return absl::InvalidArgumentError(
      absl::StrCat("unknown method option '", Sv(key),
                   "'; known options: ", absl::StrJoin(MethodOptionKeys(), ", ")));
}

absl::Status SetMethodOption(std::string_view key_equals_value, MethodOptions* method) {
  const size_t eq = key_equals_value.find('=');
  if (eq == std::string_view::npos) {
    return absl::InvalidArgumentError(
        absl::StrCat("method option '", Sv(key_equals_value), "' is not of the form key=value"));
  }
  return SetMethodOption(key_equals_value.substr(0, eq), key_equals_value.substr(eq + 1), method);
}

std::string DescribeMethod(const MethodOptions& method) {
  std::vector<std::string> parts;
  for (const Field& f : Fields()) {
    std::string value = f.get(method);
    if (f.described_unless == value) continue;
    parts.push_back(absl::StrCat(f.key, "=", value));
  }
  return absl::StrJoin(parts, " ");
}

std::vector<std::pair<std::string, std::string>> MethodOptionValues(const MethodOptions& method) {
  std::vector<std::pair<std::string, std::string>> values;
  for (const Field& f : Fields()) values.emplace_back(f.key, f.get(method));
  return values;
}

std::vector<Graph> KeyFrameGraphs(const EvolvingGraph& graph) {
  std::vector<Graph> graphs;
  graphs.reserve(graph.key_frames.size());
  for (const KeyFrame& k : graph.key_frames) graphs.push_back(k.graph);
  return graphs;
}

std::vector<FrameRange> KeyFrameRanges(const EvolvingGraph& graph) {
  std::vector<FrameRange> ranges;
  ranges.reserve(graph.key_frames.size());
  for (const KeyFrame& k : graph.key_frames) ranges.push_back({k.first_frame, k.last_frame});
  return ranges;
}

}  // namespace gallop
