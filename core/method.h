// Named method presets: every option of the analysis (docs/method.md#presets) and of the cluster
// model and alignment (sections 4-6) that together decide a similarity, under one name.
// "thesis" is the thesis' method exactly; "graphs" is the variant of it the retrieval benchmark
// (tests/bench/retrieval_bench.cc) chose; "fused" adds strain histograms to it and is the
// benchmark's best, which the command line and the server use unless told otherwise ("default").
// Also the small helpers every caller needs to turn an Analysis into the inputs of the model and
// the aligners.
#ifndef GALLOP_CORE_METHOD_H_
#define GALLOP_CORE_METHOD_H_

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/analysis/evolving_graph.h"
#include "core/analysis_pipeline.h"
#include "core/graph.h"
#include "core/method_options.h"
#include "core/similarity/alignment.h"
#include "core/similarity/motion_model.h"

namespace gallop {

// The thesis' method exactly: every option at its thesis default (docs/method.md#parameters).
MethodOptions ThesisMethod();

// The evolving-graph method the retrieval benchmark chose among the thesis' variants: its
// departures from the thesis and why are in
// docs/method.md#where-graphs-departs-from-the-thesis-and-why.
MethodOptions GraphsMethod();

// GraphsMethod() plus the strain-histogram channel, weighted in the score: the retrieval
// benchmark's best method (one more strain pass per analysis, and a subsequence DTW per
// candidate at query time).
MethodOptions FusedMethod();

// FusedMethod() with the histogram channel aligned by Smith-Waterman over a frame codebook
// (MotionModelOptions::frame_codes) instead of subsequence DTW: every channel of the score is
// then a local alignment of label sequences (docs/method.md#frame-codes).
MethodOptions MotionMethod();

// What `gallop compare/train/rank` and the server use when no method is named: FusedMethod().
MethodOptions DefaultMethod();

// "thesis" -> ThesisMethod(), "graphs" -> GraphsMethod(), "fused" and "default" ->
// FusedMethod(), "motion" -> MotionMethod() (ASCII case ignored).
// INVALID_ARGUMENT naming the unknown name and the known ones otherwise.
absl::StatusOr<MethodOptions> MethodByName(std::string_view name);

// The names MethodByName accepts, in a stable order.
std::vector<std::string> MethodNames();

// Every option as `key=value`, for reports and as the fingerprint of a method: two methods with
// equal descriptions compute equal similarities. The keys are those of MethodOptionKeys().
std::string DescribeMethod(const MethodOptions& method);
// The same as (key, value) pairs, in the order of MethodOptionKeys().
std::vector<std::pair<std::string, std::string>> MethodOptionValues(const MethodOptions& method);
// The keys SetMethodOption accepts (e.g. "tau_s", "num_clusters", "ged_mode"), stable order.
std::vector<std::string> MethodOptionKeys();

// Sets one option by key (as DescribeMethod prints it) and renames the method "custom". Does not
// check ranges (ValidateAnalysisOptions and MotionModel::Train do). INVALID_ARGUMENT naming the
// key for an unknown key or a value that does not parse (with what was expected).
absl::Status SetMethodOption(std::string_view key, std::string_view value, MethodOptions* method);
// The same for one "key=value" string; INVALID_ARGUMENT when there is no '='.
absl::Status SetMethodOption(std::string_view key_equals_value, MethodOptions* method);

// What neither ValidateAnalysisOptions nor MotionModel::Train checks: histogram_weight in [0, 1]
// and, when it or model.frame_codes is > 0, analysis.compute_histograms. INVALID_ARGUMENT naming
// the key otherwise.
absl::Status ValidateMethodScore(const MethodOptions& method);

// The score a ranking sorts by: rho when method.histogram_weight is 0, else
// w * histogram_affinity + (1 - w) * rho (HistogramAffinity of the query's histograms within the
// candidate's). Both terms and the score are in [0, 1].
double MotionScore(const MethodOptions& method, double rho, double histogram_affinity);
// The same for a bare weight in [0, 1].
double MotionScore(double histogram_weight, double rho, double histogram_affinity);

// The graph of each key frame, in key-frame order (the sequence the model labels).
std::vector<Graph> KeyFrameGraphs(const EvolvingGraph& graph);

// The frame span of each key frame, in key-frame order (for MatchedFrameRanges and
// FrameDistanceMatrix).
std::vector<FrameRange> KeyFrameRanges(const EvolvingGraph& graph);

}  // namespace gallop

#endif  // GALLOP_CORE_METHOD_H_
