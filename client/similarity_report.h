// The results of `gallop compare`, `gallop train` and `gallop rank` as plain values, as text for
// people and as one JSON document for programs. Computing a result (offline here, or on gallopd)
// and printing it are separate, so every way of computing one prints alike. JSON field names are
// stable (tests and scripts read them).
#ifndef GALLOP_CLIENT_SIMILARITY_REPORT_H_
#define GALLOP_CLIENT_SIMILARITY_REPORT_H_

#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/similarity/alignment.h"
#include "core/similarity/motion_model.h"

namespace gallop::client {

// Corresponding frame spans of the two animations (inclusive).
using MatchedFrames = std::vector<std::pair<FrameRange, FrameRange>>;

// Named wall-clock times in milliseconds, in the order they happened.
using Timings = std::vector<std::pair<std::string, double>>;

struct CompareReport {
  std::string a;  // first animation (its path)
  std::string b;
  std::string method;   // preset name, or "custom"
  std::string mode;     // "pairwise" (model fitted on the two) or "model" (labels from a file)
  std::string model;    // model file in model mode
  std::string aligner;  // "sw", "dtw" or "mdtw": which alignment gave matched_frames
  int frames_a = 0;
  int frames_b = 0;
  int key_frames_a = 0;
  int key_frames_b = 0;
  int num_clusters = 0;
  // Smith-Waterman similarity of the label sequences (docs/method.md#smith-waterman), always
  // computed.
  double rho = 0;
  double delta_ab = 0;
  double delta_aa = 0;
  double delta_bb = 0;
  // The method's score (MotionScore): rho, or mixed with histogram_affinity (A's per-frame
  // strain histograms found within B's, as a query A ranks B) when the method weighs it in.
  double score = 0;
  std::optional<double> histogram_affinity;
  std::vector<int> labels_a;
  std::vector<int> labels_b;
  // DTW / mDTW only: the warping path's summed key-frame edit distance over its length (frames).
  std::optional<double> dtw_distance;
  MatchedFrames matched_frames;
  Timings timings_ms;
};

// Fields: a, b, method, mode, model (model mode only), aligner, frames{a, b},
// key_frames{a, b}, clusters, rho, delta_ab, delta_aa, delta_bb, score, histogram_affinity (when
// the method computes histograms), dtw_distance (dtw/mdtw only),
// labels{a, b}, matched_frames[{a: {first, last}, b: {first, last}}], timings_ms{name: ms}.
nlohmann::ordered_json CompareToJson(const CompareReport& report);
std::string FormatCompareText(const CompareReport& report);

struct TrainReport {
  std::vector<std::string> inputs;  // the animations, in training order
  std::vector<int> key_frames;      // per input
  std::string method;
  std::string out;  // model file written
  int64_t bytes = 0;
  TrainingStats stats;
  Timings timings_ms;
};

// Fields: method, out, bytes, format_version, animations[{path, key_frames}], graphs,
// distinct_graphs, prototypes, prototypes_capped, prototype_radius, pca_components,
// explained_variance, clusters_requested, clusters, inertia, cluster_sizes[],
// mean_cluster_distance, timings_ms{name: ms}.
nlohmann::ordered_json TrainToJson(const TrainReport& report);
std::string FormatTrainText(const TrainReport& report);

struct RankResult {
  std::string path;
  int key_frames = 0;
  double rho = 0;
  double delta_ab = 0;  // query against this entry
  double delta_aa = 0;  // query against itself
  double delta_bb = 0;  // this entry against itself
  // What results are ordered by (MotionScore): rho unless the method weighs in the query's
  // histogram affinity within this entry (then set).
  double score = 0;
  std::optional<double> histogram_affinity;
  MatchedFrames matched_frames;  // query frames (a) against this entry's (b)
};

struct RankReport {
  std::string query;
  std::string method;
  std::string model;  // model file, or "" when trained on the corpus for this run
  int query_key_frames = 0;
  int num_clusters = 0;
  std::vector<RankResult> results;  // best first
  Timings timings_ms;
};

// Orders results by score, highest first; equal scores keep the input order (stable).
void SortRankResults(std::vector<RankResult>* results);

// Fields: query, method, model, query_key_frames, clusters, results[{rank, path, rho, delta_ab,
// delta_aa, delta_bb, score, histogram_affinity (when set), key_frames, matched_frames[...]}],
// timings_ms{name: ms}.
nlohmann::ordered_json RankToJson(const RankReport& report);
// A table: rank, rho, delta_ab, (score and histogram affinity when set,) key frames, path; then
// the best match's frame ranges.
std::string FormatRankText(const RankReport& report);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_SIMILARITY_REPORT_H_
