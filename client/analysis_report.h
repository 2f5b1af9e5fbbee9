// The result of an analysis as text for people and as one JSON document for programs. The JSON
// field names are stable (tests and scripts read them); see AnalysisToJson.
#ifndef GALLOP_CLIENT_ANALYSIS_REPORT_H_
#define GALLOP_CLIENT_ANALYSIS_REPORT_H_

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "core/analysis_pipeline.h"

namespace gallop::client {

// What the analysis itself does not know: where the mesh came from and how long reading took.
struct ReportContext {
  std::string source;
  double read_ms = 0;
};

// A segment is 'tiny' when its footprint holds fewer than max(4, N / 1000) triangles: the
// one-or-two-triangle specks that noise in real captures produces. Only a display notion; the
// analysis keeps every segment (see SpatioTemporalOptions::min_segment_voxels).
int TinySegmentFootprint(int num_triangles);
int CountTinySegments(const SpatioTemporalSegmentation& segmentation);

// Fields: report_version (1), gallop_version (the project version), source, frames, triangles,
// vertices, degenerate_triangles, degenerate_voxels, rest_sigma, rest_sigma_floor,
// previous_sigma, temporal_threshold, temporal_segments[{first, last, ds}],
// spatiotemporal_segments[{first_frame, last_frame, triangles (footprint size), voxels (deformed
// voxels)}], spatiotemporal{deformed_voxels, components, dropped_components, dropped_voxels,
// filled_triangles, merge_rounds, tiny_segments},
// key_frames[{first_frame, last_frame, active_segments[], nodes[{kind: "deformed"|"rigid",
// size}], edges[[u, v]]}], timings_ms{read, strain, temporal, adjacency, spatiotemporal, graph,
// total}, options{every option of the analysis and of its histograms by its key in
// OptionTable() (core/option_table.h), in its order, as a number, bool or name, then
// rest_frame_used (-1 for the mean metric)}.
// Keys keep the order listed here when dumped.
nlohmann::ordered_json AnalysisToJson(const Analysis& analysis, const ReportContext& context);

// Limits of the text form; the JSON form is always complete.
struct TextReportOptions {
  // At most this many non-tiny spatio-temporal segments are listed (tiny ones are only counted).
  int max_segments = 30;
  // Graphs with at most this many nodes are listed in full; larger ones by their largest nodes.
  int max_nodes = 10;
  // Edges are listed when a graph has at most this many.
  int max_edges = 20;
  // At most this many key frames are listed.
  int max_key_frames = 60;
};

// A readable multi-line summary: sizes, temporal segments, spatio-temporal segments, the
// evolving graph and the time of each stage.
std::string FormatAnalysisText(const Analysis& analysis, const ReportContext& context,
                               const TextReportOptions& options = {});

// One fixed-width table row per analysis, for scripts that compare many animations (the demo):
// name (the source's file or folder name without extension), frames, triangles, temporal
// segments, spatio-temporal segments (tiny ones in parentheses), key frames, nodes per key-frame
// graph (listed when there are at most 8 key frames, else min/mean/max) and the total time.
// FormatBriefHeader() is the matching header line. Both end with a newline.
std::string FormatBriefHeader();
std::string FormatAnalysisBrief(const Analysis& analysis, const ReportContext& context);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_ANALYSIS_REPORT_H_
