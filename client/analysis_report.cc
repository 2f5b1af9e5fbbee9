#include "client/analysis_report.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <variant>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/method_options.h"
#include "core/option_table.h"

namespace gallop::client {

int TinySegmentFootprint(int num_triangles) { return std::max(4, num_triangles / 1000); }

int CountTinySegments(const SpatioTemporalSegmentation& segmentation) {
  const size_t limit = static_cast<size_t>(TinySegmentFootprint(segmentation.num_triangles));
  return static_cast<int>(
      std::count_if(segmentation.segments.begin(), segmentation.segments.end(),
                    [&](const SpatioTemporalSegment& s) { return s.triangles.size() < limit; }));
}

namespace {

constexpr char kBriefFormat[] = "%-30s %6s %9s %8s %14s %9s  %-22s %10s\n";

}  // namespace

std::string FormatBriefHeader() {
  return absl::StrFormat(kBriefFormat, "name", "frames", "triangles", "temporal", "st (tiny)",
                         "keyframes", "nodes per graph", "total ms");
}

std::string FormatAnalysisBrief(const Analysis& a, const ReportContext& context) {
  std::filesystem::path source(context.source);
  if (!source.has_filename()) source = source.parent_path();  // "dir/" names the folder
  const std::string name = source.stem().string();
  std::string nodes;
  const std::vector<KeyFrame>& kfs = a.graph.key_frames;
  if (kfs.size() <= 8) {
    for (size_t k = 0; k < kfs.size(); ++k) {
      absl::StrAppend(&nodes, k == 0 ? "" : ",", kfs[k].graph.num_nodes());
    }
  } else {
    int lo = kfs[0].graph.num_nodes(), hi = lo;
    double sum = 0;
    for (const KeyFrame& kf : kfs) {
      lo = std::min(lo, kf.graph.num_nodes());
      hi = std::max(hi, kf.graph.num_nodes());
      sum += kf.graph.num_nodes();
    }
    nodes = absl::StrFormat("%d/%.1f/%d", lo, sum / kfs.size(), hi);
  }
  return absl::StrFormat(kBriefFormat, name, absl::StrCat(a.frames), absl::StrCat(a.triangles),
                         absl::StrCat(a.temporal.num_segments()),
                         absl::StrCat(a.spatiotemporal.segments.size(), " (",
                                      CountTinySegments(a.spatiotemporal), ")"),
                         absl::StrCat(kfs.size()), nodes,
                         absl::StrFormat("%.1f", context.read_ms + a.timings.total_ms()));
}

nlohmann::ordered_json AnalysisToJson(const Analysis& a, const ReportContext& context) {
  using Json = nlohmann::ordered_json;
  Json j;
  j["report_version"] = 1;
  j["gallop_version"] = GALLOP_VERSION;
  j["source"] = context.source;
  j["frames"] = a.frames;
  j["triangles"] = a.triangles;
  j["vertices"] = a.vertices;
  j["degenerate_triangles"] = a.degenerate_triangles;
  j["degenerate_voxels"] = a.degenerate_voxels;
  j["rest_sigma"] = a.rest_sigma;
  j["rest_sigma_floor"] = a.rest_sigma_floor;
  j["previous_sigma"] = a.previous_sigma;
  j["temporal_threshold"] = a.temporal.threshold;

  Json temporal = Json::array();
  for (int k = 0; k < a.temporal.num_segments(); ++k) {
    const int last =
        k + 1 < a.temporal.num_segments() ? a.temporal.boundaries[k + 1] - 1 : a.frames - 1;
    const double ds =
        k < static_cast<int>(a.temporal.segment_ds.size()) ? a.temporal.segment_ds[k] : 0.0;
    temporal.push_back({{"first", a.temporal.boundaries[k]}, {"last", last}, {"ds", ds}});
  }
  j["temporal_segments"] = std::move(temporal);

  Json segments = Json::array();
  for (const SpatioTemporalSegment& s : a.spatiotemporal.segments) {
    segments.push_back({{"first_frame", s.first_frame},
                        {"last_frame", s.last_frame},
                        {"triangles", s.triangles.size()},
                        {"voxels", s.deformed_voxels}});
  }
  j["spatiotemporal_segments"] = std::move(segments);
  j["spatiotemporal"] = {{"deformed_voxels", a.spatiotemporal.deformed_voxels},
                         {"components", a.spatiotemporal.num_components},
                         {"dropped_components", a.spatiotemporal.dropped_components},
                         {"dropped_voxels", a.spatiotemporal.dropped_voxels},
                         {"filled_triangles", a.spatiotemporal.filled_triangles},
                         {"merge_rounds", a.spatiotemporal.merge_rounds},
                         {"tiny_segments", CountTinySegments(a.spatiotemporal)}};

  Json key_frames = Json::array();
  for (const KeyFrame& kf : a.graph.key_frames) {
    Json nodes = Json::array();
    for (int n = 0; n < kf.graph.num_nodes(); ++n) {
      nodes.push_back({{"kind", kf.graph.kinds[n] == NodeKind::kDeformed ? "deformed" : "rigid"},
                       {"size", kf.graph.sizes[n]}});
    }
    Json edges = Json::array();
    for (const auto& [u, v] : kf.graph.edges) edges.push_back({u, v});
    key_frames.push_back({{"first_frame", kf.first_frame},
                          {"last_frame", kf.last_frame},
                          {"active_segments", kf.active_segments},
                          {"nodes", std::move(nodes)},
                          {"edges", std::move(edges)}});
  }
  j["key_frames"] = std::move(key_frames);

  const AnalysisTimings& t = a.timings;
  j["timings_ms"] = {{"read", context.read_ms},
                     {"strain", t.strain_ms},
                     {"temporal", t.temporal_ms},
                     {"adjacency", t.adjacency_ms},
                     {"spatiotemporal", t.spatiotemporal_ms},
                     {"graph", t.graph_ms},
                     {"total", context.read_ms + t.total_ms()}};
  // Every option of the analysis and of its histograms, by key, then the rest frame used.
  nlohmann::ordered_json options = nlohmann::ordered_json::object();
  MethodOptions method;
  method.analysis = a.options;
  for (const OptionSpec& spec : OptionTable()) {
    if (spec.group != OptionGroup::kAnalysis && spec.group != OptionGroup::kHistograms) continue;
    std::visit([&](const auto& value) { options[spec.key] = value; }, spec.get(method));
  }
  options["rest_frame_used"] = a.rest_frame;
  j["options"] = std::move(options);
  return j;
}

std::string FormatAnalysisText(const Analysis& a, const ReportContext& context,
                               const TextReportOptions& options) {
  std::string out;
  absl::StrAppend(&out, "Gallop analysis of ", context.source.empty() ? "<mesh>" : context.source,
                  "\n");
  absl::StrAppendFormat(&out, "  mesh: %d frames, %d vertices, %d triangles\n", a.frames,
                        a.vertices, a.triangles);
  absl::StrAppendFormat(&out, "  degenerate triangles: %d (%d voxels forced to strain 0)\n",
                        a.degenerate_triangles, a.degenerate_voxels);

  // Temporal segmentation.
  const TemporalSegmentation& ts = a.temporal;
  absl::StrAppendFormat(
      &out,
      "\nTemporal segmentation (rest pose, %s; theta1 %g, theta2 %g, "
      "rho %.4g): %d segments\n",
      a.rest_frame < 0 ? std::string("mean metric") : absl::StrCat("frame ", a.rest_frame),
      ts.options.theta1, ts.options.theta2, ts.threshold, ts.num_segments());
  absl::StrAppend(&out, "      #  frames          length  Ds\n");
  for (int k = 0; k < ts.num_segments(); ++k) {
    const int first = ts.boundaries[k];
    const int last = k + 1 < ts.num_segments() ? ts.boundaries[k + 1] - 1 : a.frames - 1;
    const double ds = k < static_cast<int>(ts.segment_ds.size()) ? ts.segment_ds[k] : 0.0;
    absl::StrAppendFormat(&out, "  %5d  %-15s %6d  %.4g\n", k, absl::StrCat(first, "-", last),
                          last - first + 1, ds);
  }

  // Spatio-temporal segmentation.
  const SpatioTemporalSegmentation& st = a.spatiotemporal;
  const int tiny_limit = TinySegmentFootprint(a.triangles);
  const int tiny = CountTinySegments(st);
  absl::StrAppendFormat(&out,
                        "\nSpatio-temporal segmentation (%s pose; tau_s %g, "
                        "min_segment_voxels %d): %d segments, %d tiny (footprint < %d "
                        "triangles)\n",
                        a.options.segment_reference == ReferencePose::kRest ? "rest" : "previous",
                        st.options.tau_s, st.options.min_segment_voxels, st.segments.size(), tiny,
                        tiny_limit);
  absl::StrAppendFormat(&out, "  %d deformed voxels in %d components", st.deformed_voxels,
                        st.num_components);
  if (st.dropped_components > 0) {
    absl::StrAppendFormat(&out, "; dropped %d components (%d voxels) below min_segment_voxels",
                          st.dropped_components, st.dropped_voxels);
  }
  if (st.filled_triangles > 0) {
    absl::StrAppendFormat(&out, "; %d triangles added by fill_holes_fraction %g",
                          st.filled_triangles, st.options.fill_holes_fraction);
  }
  absl::StrAppend(&out, "\n");
  if (st.segments.size() > static_cast<size_t>(tiny)) {
    absl::StrAppend(&out, "      #  frames          footprint  voxels\n");
  }
  int listed = 0, unlisted = 0;
  for (size_t k = 0; k < st.segments.size(); ++k) {
    const SpatioTemporalSegment& s = st.segments[k];
    if (s.triangles.size() < static_cast<size_t>(tiny_limit)) continue;
    if (listed >= options.max_segments) {
      ++unlisted;
      continue;
    }
    absl::StrAppendFormat(&out, "  %5d  %-15s %9d  %d\n", k,
                          absl::StrCat(s.first_frame, "-", s.last_frame), s.triangles.size(),
                          s.deformed_voxels);
    ++listed;
  }
  if (unlisted > 0) absl::StrAppendFormat(&out, "  ... %d more (see --json)\n", unlisted);
  if (tiny > 0) absl::StrAppendFormat(&out, "  (%d tiny segments not listed)\n", tiny);

  // Evolving graph: small graphs in full, large ones (real captures) as counts plus their
  // largest nodes, so that one key frame stays one or two lines.
  absl::StrAppendFormat(&out,
                        "\nEvolving graph: %d key frames (D = deformed, R = rigid; size in "
                        "triangles)\n",
                        a.graph.key_frames.size());
  const int shown_key_frames =
      std::min(static_cast<int>(a.graph.key_frames.size()), options.max_key_frames);
  for (int k = 0; k < shown_key_frames; ++k) {
    const KeyFrame& kf = a.graph.key_frames[k];
    const Graph& g = kf.graph;
    int deformed = 0;
    for (NodeKind kind : g.kinds) deformed += kind == NodeKind::kDeformed;
    absl::StrAppendFormat(&out, "  g%-3d frames %-11s %d nodes (%d D, %d R), %d edges\n", k,
                          absl::StrCat(kf.first_frame, "-", kf.last_frame), g.num_nodes(), deformed,
                          g.num_nodes() - deformed, g.num_edges());
    std::vector<int> order(g.num_nodes());
    for (int n = 0; n < g.num_nodes(); ++n) order[n] = n;
    const bool full = g.num_nodes() <= options.max_nodes;
    if (!full) {
      std::stable_sort(order.begin(), order.end(),
                       [&](int x, int y) { return g.sizes[x] > g.sizes[y]; });
      order.resize(options.max_nodes);
    }
    absl::StrAppend(&out, full ? "        nodes:" : "        largest nodes:");
    for (int n : order) {
      absl::StrAppendFormat(&out, " %d:%c%d", n, g.kinds[n] == NodeKind::kDeformed ? 'D' : 'R',
                            g.sizes[n]);
    }
    absl::StrAppend(&out, "\n");
    if (g.num_edges() > 0 && g.num_edges() <= options.max_edges) {
      absl::StrAppend(&out, "        edges:");
      for (const auto& [u, v] : g.edges) absl::StrAppendFormat(&out, " %d-%d", u, v);
      absl::StrAppend(&out, "\n");
    }
  }
  if (shown_key_frames < static_cast<int>(a.graph.key_frames.size())) {
    absl::StrAppendFormat(&out, "  ... %d more key frames (see --json)\n",
                          a.graph.key_frames.size() - shown_key_frames);
  }

  const AnalysisTimings& t = a.timings;
  absl::StrAppendFormat(&out,
                        "\nTimings (ms): read %.1f, strain %.1f, temporal %.1f, adjacency %.1f, "
                        "spatio-temporal %.1f, graph %.1f; total %.1f\n",
                        context.read_ms, t.strain_ms, t.temporal_ms, t.adjacency_ms,
                        t.spatiotemporal_ms, t.graph_ms, context.read_ms + t.total_ms());
  return out;
}

}  // namespace gallop::client
