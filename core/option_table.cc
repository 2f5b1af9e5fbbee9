// The option table. See option_table.h; the entries are in OptionTable() below.
#include "core/option_table.h"

#include <cmath>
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

constexpr double kInf = std::numeric_limits<double>::infinity();

OptionRange Closed(double min, double max) { return {min, max, false, false}; }
OptionRange AtLeast(double min) { return {min, kInf, false, false}; }
OptionRange Above(double min) { return {min, kInf, true, false}; }
// [min, max)
OptionRange BelowMax(double min, double max) { return {min, max, false, true}; }
// (min, max]
OptionRange AboveMin(double min, double max) { return {min, max, true, false}; }
OptionRange Unbounded() { return {}; }

// Stores `v` in `out` when it is of T's kind and fits; else returns what was expected.
template <typename T>
std::string Assign(const OptionValue& v, T& out) {
  if constexpr (std::is_same_v<T, bool>) {
    if (!std::holds_alternative<bool>(v)) return "true or false";
    out = std::get<bool>(v);
  } else if constexpr (std::is_floating_point_v<T>) {
    if (const int64_t* i = std::get_if<int64_t>(&v)) {
      out = static_cast<T>(*i);
    } else if (const double* d = std::get_if<double>(&v)) {
      out = static_cast<T>(*d);
    } else {
      return "a finite number";
    }
  } else {
    const int64_t* i = std::get_if<int64_t>(&v);
    if (i == nullptr) return "an integer";
    // A member narrower than int64_t cannot hold every value. The unsigned seed takes the
    // integer's two's complement bits, so every int64_t names a seed.
    if constexpr (std::is_signed_v<T> && sizeof(T) < sizeof(int64_t)) {
      if (*i < int64_t{std::numeric_limits<T>::min()} ||
          *i > int64_t{std::numeric_limits<T>::max()}) {
        return absl::StrCat("an integer in [", std::numeric_limits<T>::min(), ", ",
                            std::numeric_limits<T>::max(), "]");
      }
    }
    out = static_cast<T>(*i);
  }
  return "";
}

// Builds one entry; the chained setters keep each entry on a line or two.
struct Entry {
  OptionSpec spec;
  Entry&& Flag(std::string flag) && {
    spec.flag = std::move(flag);
    return std::move(*this);
  }
  Entry&& Group(OptionGroup group) && {
    spec.group = group;
    return std::move(*this);
  }
  Entry&& Undescribed(std::string value) && {
    spec.described_unless = std::move(value);
    return std::move(*this);
  }
  Entry&& NotMethodKey() && {
    spec.method_key = false;
    return std::move(*this);
  }
};

// A number or bool reached through `ref`, a generic lambda returning a reference to it.
template <typename Ref>
Entry Value(std::string key, std::string field, Ref ref, OptionRange range, std::string help) {
  Entry e;
  e.spec.key = std::move(key);
  e.spec.field = std::move(field);
  e.spec.range = range;
  e.spec.help = std::move(help);
  using T = std::remove_cvref_t<decltype(ref(std::declval<MethodOptions&>()))>;
  if constexpr (std::is_same_v<T, bool>) {
    e.spec.type = OptionType::kBool;
  } else if constexpr (std::is_floating_point_v<T>) {
    e.spec.type = OptionType::kDouble;
  } else {
    e.spec.type = OptionType::kInt;
  }
  e.spec.get = [ref](const MethodOptions& m) -> OptionValue {
    if constexpr (std::is_same_v<T, bool>) {
      return ref(m);
    } else if constexpr (std::is_floating_point_v<T>) {
      return static_cast<double>(ref(m));
    } else {
      return static_cast<int64_t>(ref(m));
    }
  };
  e.spec.set = [ref](const OptionValue& v, MethodOptions* m) { return Assign(v, ref(*m)); };
  return e;
}

template <typename Ref>
Entry Bool(std::string key, std::string field, Ref ref, std::string help) {
  return Value(std::move(key), std::move(field), ref, Unbounded(), std::move(help));
}

// An enum reached through `ref`, with its names.
template <typename Ref, typename E>
Entry Enum(std::string key, std::string field, Ref ref,
           std::vector<std::pair<std::string, E>> names, std::string help) {
  Entry e;
  e.spec.key = std::move(key);
  e.spec.field = std::move(field);
  e.spec.type = OptionType::kEnum;
  e.spec.help = std::move(help);
  for (const auto& [name, value] : names) e.spec.names.push_back(name);
  e.spec.get = [ref, names](const MethodOptions& m) -> OptionValue {
    for (const auto& [name, value] : names) {
      if (ref(m) == value) return name;
    }
    return std::string("?");
  };
  e.spec.set = [ref, names](const OptionValue& v, MethodOptions* m) -> std::string {
    const std::string* text = std::get_if<std::string>(&v);
    const std::string lower = text == nullptr ? "" : absl::AsciiStrToLower(*text);
    std::vector<std::string> known;
    for (const auto& [name, value] : names) {
      if (lower == name) {
        ref(*m) = value;
        return "";
      }
      known.push_back(name);
    }
    return absl::StrJoin(known, ", ");
  };
  return e;
}

// The member `path` of MethodOptions: its name for messages and a reference to it.
#define GALLOP_MEMBER(path) \
#path, [](auto& m) -> auto& { return m.path; }

std::vector<OptionSpec> BuildTable() {
  constexpr OptionGroup kHist = OptionGroup::kHistograms;
  constexpr OptionGroup kModel = OptionGroup::kModel;
  std::vector<Entry> entries;
  // Analysis (AnalysisOptions); the order is DescribeMethod's.
  entries.push_back(Value("rest_frame", GALLOP_MEMBER(analysis.strain.rest_frame), AtLeast(0),
                          "Reference frame of the rest-pose strains (temporal segmentation)")
                        .Flag("rest-frame"));
  entries.push_back(
      Enum("rest_pose", GALLOP_MEMBER(analysis.strain.rest_pose),
           std::vector<std::pair<std::string, RestPose>>{{"frame", RestPose::kFrame},
                                                         {"mean", RestPose::kMeanMetric},
                                                         {"closest", RestPose::kClosestToMean}},
           "Rest pose: rest_frame, the mean metric, or the frame closest to it"));
  entries.push_back(Value("degenerate_ratio", GALLOP_MEMBER(analysis.strain.degenerate_area_ratio),
                          AtLeast(0),
                          "Triangles with area below this times the mean frame-0 area get strain 0")
                        .Flag("degenerate-ratio"));
  entries.push_back(
      Enum("normalization", GALLOP_MEMBER(analysis.strain.normalization),
           std::vector<std::pair<std::string, StrainNormalization>>{
               {"gaussian", StrainNormalization::kGaussian},
               {"thesis", StrainNormalization::kThesisPrinted},
               {"none", StrainNormalization::kNone}},
           "Strain normalization: gaussian (the thesis), thesis (as printed), none (raw)")
          .Flag("normalization"));
  entries.push_back(
      Enum("segment_reference", GALLOP_MEMBER(analysis.segment_reference),
           std::vector<std::pair<std::string, ReferencePose>>{
               {"previous", ReferencePose::kPrevious}, {"rest", ReferencePose::kRest}},
           "Pose the spatio-temporal strains are taken against"));
  entries.push_back(Value("previous_lag", GALLOP_MEMBER(analysis.strain.previous_lag), Above(0),
                          "Previous-pose lag, frames"));
  entries.push_back(
      Value("previous_lag_seconds", GALLOP_MEMBER(analysis.previous_lag_seconds), AtLeast(0),
            "Extension (0 = the thesis): previous-pose strains against the pose this many "
            "seconds back (reads --frame-rate)")
          .Flag("previous-lag-seconds"));
  entries.push_back(
      Value("surface_smoothing", GALLOP_MEMBER(analysis.strain.surface_smoothing_iterations),
            AtLeast(0),
            "Extension (0 = the thesis): Taubin smoothing iterations of every frame before "
            "strains")
          .Flag("surface-smoothing"));
  entries.push_back(Value("smoothing_edge", GALLOP_MEMBER(analysis.strain.surface_smoothing_edge),
                          AtLeast(0), "Taubin filter edge length, mesh diagonals (0 = automatic)")
                        .Undescribed("0"));
  entries.push_back(
      Value("temporal_smoothing", GALLOP_MEMBER(analysis.strain.temporal_smoothing_frames),
            AtLeast(0),
            "Extension (0 = the thesis): Gaussian filter of vertex trajectories before strains, "
            "standard deviation in frames")
          .Flag("temporal-smoothing"));
  entries.push_back(
      Value("auto_smoothing_noise", GALLOP_MEMBER(analysis.strain.auto_smoothing_noise), AtLeast(0),
            "Extension (0 = the thesis): choose --temporal-smoothing per animation, the least at "
            "which the estimated strain noise-to-signal ratio is this or less")
          .Flag("auto-smoothing-noise"));
  entries.push_back(Value("noise_floor", GALLOP_MEMBER(analysis.strain.noise_floor), AtLeast(0),
                          "Extension (0 = the thesis): subtract this times the estimated mean "
                          "noise strain from every strain before normalisation")
                        .Flag("noise-floor"));
  entries.push_back(
      Value("noise_sigma_factor", GALLOP_MEMBER(analysis.strain.noise_sigma_factor), AtLeast(0),
            "Extension (0 = the thesis): normalise strains by a width of at least this times "
            "twice the estimated mean noise strain")
          .Flag("noise-sigma-factor"));
  entries.push_back(Value("theta1", GALLOP_MEMBER(analysis.temporal.theta1), Closed(0, 1),
                          "Temporal threshold rho = theta1 * max Ds")
                        .Flag("theta1"));
  entries.push_back(Value("theta2", GALLOP_MEMBER(analysis.temporal.theta2), Closed(0, 1),
                          "Temporal segments shorter than theta2 * frames are merged")
                        .Flag("theta2"));
  entries.push_back(Value("tau_s", GALLOP_MEMBER(analysis.spatiotemporal.tau_s), Closed(0, 1),
                          "A voxel is deformed when its normalized previous-pose strain >= tau_s")
                        .Flag("tau-s"));
  entries.push_back(Value("min_segment_voxels",
                          GALLOP_MEMBER(analysis.spatiotemporal.min_segment_voxels), AtLeast(0),
                          "Drop deformed components with fewer voxels than this (0 keeps all)")
                        .Flag("min-segment-voxels"));
  entries.push_back(
      Value("fill_holes_fraction", GALLOP_MEMBER(analysis.spatiotemporal.fill_holes_fraction),
            BelowMax(0, 1),
            "Extension (0 = the thesis): add enclosed rigid pieces up to this fraction of the "
            "triangles to each deformed footprint")
          .Flag("fill-holes-fraction"));
  entries.push_back(
      Value("min_segment_fraction", GALLOP_MEMBER(analysis.spatiotemporal.min_segment_fraction),
            Closed(0, 1),
            "Extension (0 = the thesis): also drop components with fewer voxels than this "
            "fraction of frames x triangles")
          .Flag("min-segment-fraction"));
  entries.push_back(
      Value("min_segment_seconds", GALLOP_MEMBER(analysis.min_segment_seconds), AtLeast(0),
            "Extension (0 = the thesis): also drop components smaller than this share of the "
            "triangles times seconds (reads --frame-rate)")
          .Flag("min-segment-seconds"));
  entries.push_back(
      Value("min_footprint_fraction", GALLOP_MEMBER(analysis.spatiotemporal.min_footprint_fraction),
            Closed(0, 1),
            "Extension (0 = the thesis): drop components whose footprint is smaller than this "
            "fraction of the triangles")
          .Flag("min-footprint-fraction"));
  entries.push_back(
      Value("hysteresis_ratio", GALLOP_MEMBER(analysis.spatiotemporal.hysteresis_ratio),
            AboveMin(0, 1),
            "Extension (1 = the thesis): voxels >= ratio * tau_s join components that reach "
            "tau_s")
          .Flag("hysteresis-ratio"));
  entries.push_back(Bool("split_at_temporal_boundaries",
                         GALLOP_MEMBER(analysis.spatiotemporal.split_at_temporal_boundaries),
                         "Extension (off = the thesis): no spatio-temporal segment crosses a "
                         "temporal segment boundary")
                        .Flag("temporal-first"));
  entries.push_back(
      Value("min_key_frame_fraction", GALLOP_MEMBER(analysis.graph.min_key_frame_fraction),
            Closed(0, 1),
            "Extension (0 = the thesis): key frames shorter than this fraction of the frames "
            "are absorbed into their neighbour")
          .Flag("min-key-frame-fraction"));
  entries.push_back(Bool("local_footprints", GALLOP_MEMBER(analysis.graph.local_footprints),
                         "Extension (off = the thesis): a deformed node holds only the triangles "
                         "its components hold during the key frame")
                        .Flag("local-footprints"));
  entries.push_back(Value("hole_fraction", GALLOP_MEMBER(analysis.graph.hole_fraction),
                          BelowMax(0, 1),
                          "Extension (0 = the thesis), with --local-footprints: rigid regions up "
                          "to this fraction of the triangles touching a deformed node join it")
                        .Flag("hole-fraction"));
  entries.push_back(
      Bool("merge_isomorphic_key_frames", GALLOP_MEMBER(analysis.graph.merge_isomorphic_key_frames),
           "Extension (off = the thesis): consecutive key frames with isomorphic graphs become "
           "one")
          .Flag("merge-isomorphic-key-frames"));
  entries.push_back(Bool("histograms", GALLOP_MEMBER(analysis.compute_histograms),
                         "Extension (off = the thesis): compute per-frame strain histograms"));
  // Strain histograms (StrainHistogramOptions), checked only when computed.
  entries.push_back(Value("histogram_bins", GALLOP_MEMBER(analysis.histograms.bins), Closed(1, 256),
                          "Bins of each per-frame strain histogram")
                        .Group(kHist));
  entries.push_back(Value("histogram_smoothing",
                          GALLOP_MEMBER(analysis.histograms.surface_smoothing_iterations),
                          AtLeast(0), "Taubin smoothing iterations before the histograms' strains")
                        .Group(kHist));
  entries.push_back(Value("histogram_smoothing_edge",
                          GALLOP_MEMBER(analysis.histograms.surface_smoothing_edge), AtLeast(0),
                          "The histograms' Taubin filter edge length (0 = automatic)")
                        .Group(kHist)
                        .Undescribed("0"));
  entries.push_back(Value("histogram_coarsen_edge", GALLOP_MEMBER(analysis.histograms.coarsen_edge),
                          AtLeast(0),
                          "Histograms of a finer mesh on one coarsened to this edge (0 = off)")
                        .Group(kHist)
                        .Undescribed("0"));
  entries.push_back(Bool("histogram_area_weighted",
                         GALLOP_MEMBER(analysis.histograms.area_weighted),
                         "Histogram rows as shares of the surface area, not of the triangles")
                        .Group(kHist)
                        .Undescribed("false"));
  entries.push_back(Value("histogram_noise_sigma_factor",
                          GALLOP_MEMBER(analysis.histograms.noise_sigma_factor), AtLeast(0),
                          "The histograms' width is at least this times the noise strain")
                        .Group(kHist));
  entries.push_back(Value("histogram_lag_seconds", GALLOP_MEMBER(analysis.histograms.lag_seconds),
                          AtLeast(0), "The histograms' previous pose, seconds back (0 = 1 frame)")
                        .Group(kHist));
  entries.push_back(Value("histogram_sigma", GALLOP_MEMBER(analysis.histograms.sigma), AtLeast(0),
                          "Fixed histogram width, strain (0 = relative to the clip)")
                        .Group(kHist)
                        .Undescribed("0"));
  // Cluster model (MotionModelOptions).
  entries.push_back(Value("num_clusters", GALLOP_MEMBER(model.num_clusters), AtLeast(1),
                          "Clusters K of the model (capped by the distinct graphs)")
                        .Group(kModel));
  entries.push_back(Value("pca_variance", GALLOP_MEMBER(model.pca_variance), AboveMin(0, 1),
                          "Share of the variance the kept PCA components explain")
                        .Group(kModel));
  entries.push_back(Value("pca_components", GALLOP_MEMBER(model.pca_components), AtLeast(0),
                          "PCA components kept (0 = by pca_variance)")
                        .Group(kModel));
  entries.push_back(Value("max_prototypes", GALLOP_MEMBER(model.max_prototypes), AtLeast(1),
                          "Prototype graphs of the embedding, at most")
                        .Group(kModel));
  entries.push_back(Value("kmeans_restarts", GALLOP_MEMBER(model.kmeans_restarts), AtLeast(1),
                          "K-means restarts; the least inertia wins")
                        .Group(kModel));
  entries.push_back(Value("kmeans_max_iterations", GALLOP_MEMBER(model.kmeans_max_iterations),
                          AtLeast(1), "K-means iterations per restart, at most")
                        .Group(kModel));
  entries.push_back(
      Value("seed", GALLOP_MEMBER(model.seed), Unbounded(), "Seed of the K-means restarts")
          .Group(kModel));
  entries.push_back(Value("gap_beta", GALLOP_MEMBER(model.gap_beta), AtLeast(0),
                          "Smith-Waterman gap cost, times the mean cluster distance")
                        .Group(kModel));
  entries.push_back(Bool("distinct_prototypes", GALLOP_MEMBER(model.distinct_prototypes),
                         "Prototypes are distinct graphs")
                        .Group(kModel));
  entries.push_back(Value("frame_codes", GALLOP_MEMBER(model.frame_codes), AtLeast(0),
                          "Frame codebook size: K-means centres over histogram rows (0 = none)")
                        .Group(kModel)
                        .Undescribed("0"));
  entries.push_back(Value("frame_code_gap_beta", GALLOP_MEMBER(model.frame_code_gap_beta),
                          AtLeast(0),
                          "Frame-code alignment gap cost, times the mean centre distance")
                        .Group(kModel)
                        .Undescribed("0.08"));
  entries.push_back(Value("frame_code_step_seconds", GALLOP_MEMBER(model.frame_code_step_seconds),
                          AtLeast(0),
                          "Seconds between two frame codes (0 = one code per histogram row)")
                        .Group(kModel)
                        .Undescribed("0"));
  // Graph edit distance (GedOptions).
  entries.push_back(
      Enum("ged_mode", GALLOP_MEMBER(model.ged.mode),
           std::vector<std::pair<std::string, GedMode>>{{"auto", GedMode::kAuto},
                                                        {"exact", GedMode::kExact},
                                                        {"beam", GedMode::kBeam},
                                                        {"bipartite", GedMode::kBipartite}},
           "Graph edit distance: auto, exact, beam or bipartite")
          .Group(kModel));
  entries.push_back(Value("exact_max_nodes", GALLOP_MEMBER(model.ged.exact_max_nodes), Unbounded(),
                          "ged_mode=auto: exact up to this many nodes, beam beyond")
                        .Group(kModel));
  entries.push_back(Value("beam_width", GALLOP_MEMBER(model.ged.beam_width), Unbounded(),
                          "Beam search width (at least 1 is used)")
                        .Group(kModel));
  entries.push_back(Bool("node_kind_cost", GALLOP_MEMBER(model.ged.node_kind_cost),
                         "Substituting a rigid for a deformed node costs 1")
                        .Group(kModel));
  // Scoring.
  entries.push_back(Value("histogram_weight", GALLOP_MEMBER(histogram_weight), Closed(0, 1),
                          "Weight of the strain-histogram affinity in the score (0 = rho alone)")
                        .Group(OptionGroup::kScore));
  // Not method options: a property of the input, and a setting only code sets.
  entries.push_back(Value("frame_rate", GALLOP_MEMBER(analysis.frame_rate), Above(0),
                          "Playback rate of the input, frames per second (lags in seconds use it)")
                        .Flag("frame-rate")
                        .NotMethodKey());
  entries.push_back(Value("fixed_sigma", GALLOP_MEMBER(analysis.strain.fixed_sigma), AtLeast(0),
                          "Fixed normalisation width, strain (0 = from the strains)")
                        .NotMethodKey());
  std::vector<OptionSpec> table;
  for (Entry& e : entries) table.push_back(std::move(e.spec));
  return table;
}

#undef GALLOP_MEMBER

// The last component of a member path.
std::string_view Leaf(std::string_view field) {
  const size_t dot = field.rfind('.');
  return dot == std::string_view::npos ? field : field.substr(dot + 1);
}

}  // namespace

const std::vector<OptionSpec>& OptionTable() {
  static const std::vector<OptionSpec>* table = new std::vector<OptionSpec>(BuildTable());
  return *table;
}

const OptionSpec* FindOption(std::string_view key) {
  for (const OptionSpec& spec : OptionTable()) {
    if (spec.key == key) return &spec;
  }
  return nullptr;
}

std::string FormatOptionValue(const OptionValue& value) {
  if (const bool* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  if (const int64_t* i = std::get_if<int64_t>(&value)) return absl::StrCat(*i);
  if (const double* d = std::get_if<double>(&value)) return absl::StrCat(*d);
  return std::get<std::string>(value);
}

std::string SetOptionFromText(const OptionSpec& spec, std::string_view text,
                              MethodOptions* method) {
  switch (spec.type) {
    case OptionType::kBool: {
      bool b = false;
      if (!absl::SimpleAtob(Sv(text), &b)) return "true or false";
      return spec.set(b, method);
    }
    case OptionType::kInt: {
      int64_t i = 0;
      if (!absl::SimpleAtoi(Sv(text), &i)) return "an integer";
      return spec.set(i, method);
    }
    case OptionType::kDouble: {
      double d = 0;
      if (!absl::SimpleAtod(Sv(text), &d) || !std::isfinite(d)) return "a finite number";
      return spec.set(d, method);
    }
    case OptionType::kEnum:
      return spec.set(std::string(text), method);
  }
  return "a value";
}

std::string OptionRangeText(const OptionSpec& spec) {
  if (spec.type != OptionType::kInt && spec.type != OptionType::kDouble) return "";
  const OptionRange& r = spec.range;
  const bool has_min = std::isfinite(r.min);
  const bool has_max = std::isfinite(r.max);
  if (has_min && has_max) {
    return absl::StrCat("in ", r.min_open ? "(" : "[", r.min, ", ", r.max, r.max_open ? ")" : "]");
  }
  if (has_min) return absl::StrCat(r.min_open ? "> " : ">= ", r.min);
  if (has_max) return absl::StrCat(r.max_open ? "< " : "<= ", r.max);
  return "";
}

std::string OptionExpectation(const OptionSpec& spec) {
  const std::string range = OptionRangeText(spec);
  const std::string sep = range.empty() ? "" : " ";
  switch (spec.type) {
    case OptionType::kBool:
      return "true or false";
    case OptionType::kInt:
      return absl::StrCat("an integer", sep, range);
    case OptionType::kDouble:
      return absl::StrCat("a finite number", sep, range);
    case OptionType::kEnum:
      return absl::StrCat("one of ", absl::StrJoin(spec.names, ", "));
  }
  return "a value";
}

bool OptionInRange(const OptionSpec& spec, const OptionValue& value) {
  double v = 0;
  if (const int64_t* i = std::get_if<int64_t>(&value)) {
    v = static_cast<double>(*i);
  } else if (const double* d = std::get_if<double>(&value)) {
    if (!std::isfinite(*d)) return false;
    v = *d;
  } else {
    return true;
  }
  const OptionRange& r = spec.range;
  const bool above = r.min_open ? v > r.min : v >= r.min;
  const bool below = r.max_open ? v < r.max : v <= r.max;
  return above && below;
}

std::string OptionGroupError(const MethodOptions& method, OptionGroup group) {
  for (const OptionSpec& spec : OptionTable()) {
    if (spec.group != group) continue;
    const OptionValue value = spec.get(method);
    if (OptionInRange(spec, value)) continue;
    // Named as the member is (as the stages document it), and by the key where that differs.
    const std::string label =
        absl::StrCat(group == OptionGroup::kHistograms ? "histogram " : "", Sv(Leaf(spec.field)));
    return absl::StrCat(label, " = ", FormatOptionValue(value), ", expected ",
                        OptionExpectation(spec),
                        label == spec.key ? "" : absl::StrCat(" (option ", spec.key, ")"));
  }
  return "";
}

}  // namespace gallop
