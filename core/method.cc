// Method presets and their textual form. See method.h.
#include "core/method.h"

#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/option_table.h"

namespace gallop {
namespace {

// absl here predates std::string_view interoperability.
absl::string_view Sv(std::string_view s) { return absl::string_view(s.data(), s.size()); }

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
  // - A mesh at least twice as fine as the tuning part's finest (a relative mean edge of 0.0135)
  //   has its histograms taken on a copy coarsened to that resolution: the surface filter's reach
  //   is counted in edges, so on a finer mesh it leaves more of the same vertex noise
  //   (docs/method.md#coarsening). No mesh of the tuning part is that fine, so the setting is
  //   judged on the held-out part alone (docs/benchmarks.md#coarsening).
  // - Each triangle counts by its share of the frame's surface area, not as one in N: a body
  //   triangulated finely in places (a head, hooves) then weighs by its surface, not its
  //   triangle count. On the tuning part it ranks better and tells bodies apart better
  //   (docs/benchmarks.md#area-weighted).
  // - More weight on the histograms ranks better and tells bodies apart worse: 0.85 balances them.
  method.analysis.compute_histograms = true;
  method.analysis.histograms.bins = 16;
  method.analysis.histograms.surface_smoothing_iterations = 480;
  method.analysis.histograms.noise_sigma_factor = 2.25;
  method.analysis.histograms.lag_seconds = 0.3;
  method.analysis.histograms.sigma = 1.5;
  method.analysis.histograms.coarsen_edge = 0.0135;
  method.analysis.histograms.area_weighted = true;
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
  if (const std::string error = OptionGroupError(method, OptionGroup::kScore); !error.empty()) {
    return absl::InvalidArgumentError(error);
  }
  const double w = method.histogram_weight;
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
  for (const OptionSpec& spec : OptionTable()) {
    if (spec.method_key) keys.push_back(spec.key);
  }
  return keys;
}

absl::Status SetMethodOption(std::string_view key, std::string_view value, MethodOptions* method) {
  const OptionSpec* spec = FindOption(key);
  if (spec == nullptr || !spec->method_key) {
    return absl::InvalidArgumentError(
        absl::StrCat("unknown method option '", Sv(key),
                     "'; known options: ", absl::StrJoin(MethodOptionKeys(), ", ")));
  }
  const std::string expected = SetOptionFromText(*spec, value, method);
  if (!expected.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("method option ", Sv(key), " = '", Sv(value), "': expected ", expected));
  }
  method->name = "custom";
  return absl::OkStatus();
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
  for (const OptionSpec& spec : OptionTable()) {
    if (!spec.method_key) continue;
    std::string value = FormatOptionValue(spec.get(method));
    if (spec.described_unless == value) continue;
    parts.push_back(absl::StrCat(spec.key, "=", value));
  }
  return absl::StrJoin(parts, " ");
}

std::vector<std::pair<std::string, std::string>> MethodOptionValues(const MethodOptions& method) {
  std::vector<std::pair<std::string, std::string>> values;
  for (const OptionSpec& spec : OptionTable()) {
    if (spec.method_key) values.emplace_back(spec.key, FormatOptionValue(spec.get(method)));
  }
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
