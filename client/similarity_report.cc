#include "client/similarity_report.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace gallop::client {
namespace {

nlohmann::ordered_json RangeJson(const FrameRange& r) {
  nlohmann::ordered_json j;
  j["first"] = r.first;
  j["last"] = r.last;
  return j;
}

nlohmann::ordered_json MatchesJson(const MatchedFrames& matches) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const auto& [a, b] : matches) {
    nlohmann::ordered_json m;
    m["a"] = RangeJson(a);
    m["b"] = RangeJson(b);
    list.push_back(std::move(m));
  }
  return list;
}

nlohmann::ordered_json TimingsJson(const Timings& timings) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [name, ms] : timings) j[name] = ms;
  return j;
}

std::string TimingsText(const Timings& timings) {
  std::string out = "timings:";
  for (const auto& [name, ms] : timings) absl::StrAppendFormat(&out, " %s %.1f ms,", name, ms);
  if (!timings.empty()) out.pop_back();
  return out + "\n";
}

// At most `limit` blocks, then how many were left out.
std::string MatchesText(const MatchedFrames& matches, const char* a_name, const char* b_name,
                        size_t limit) {
  std::string out;
  if (matches.empty()) return "  (no frames matched)\n";
  for (size_t k = 0; k < matches.size() && k < limit; ++k) {
    const auto& [a, b] = matches[k];
    absl::StrAppendFormat(&out, "  %s frames %4d-%-4d <-> %s frames %4d-%d\n", a_name, a.first,
                          a.last, b_name, b.first, b.last);
  }
  if (matches.size() > limit) {
    absl::StrAppendFormat(&out, "  ... %d more blocks (--json lists all)\n",
                          static_cast<int>(matches.size() - limit));
  }
  return out;
}

}  // namespace

nlohmann::ordered_json CompareToJson(const CompareReport& r) {
  nlohmann::ordered_json j;
  j["a"] = r.a;
  j["b"] = r.b;
  j["method"] = r.method;
  j["mode"] = r.mode;
  if (r.mode == "model") j["model"] = r.model;
  j["aligner"] = r.aligner;
  j["frames"] = {{"a", r.frames_a}, {"b", r.frames_b}};
  j["key_frames"] = {{"a", r.key_frames_a}, {"b", r.key_frames_b}};
  j["clusters"] = r.num_clusters;
  j["rho"] = r.rho;
  j["delta_ab"] = r.delta_ab;
  j["delta_aa"] = r.delta_aa;
  j["delta_bb"] = r.delta_bb;
  j["score"] = r.score;
  if (r.histogram_affinity) j["histogram_affinity"] = *r.histogram_affinity;
  if (r.dtw_distance) j["dtw_distance"] = *r.dtw_distance;
  j["labels"] = {{"a", r.labels_a}, {"b", r.labels_b}};
  j["matched_frames"] = MatchesJson(r.matched_frames);
  j["timings_ms"] = TimingsJson(r.timings_ms);
  return j;
}

std::string FormatCompareText(const CompareReport& r) {
  std::string out;
  absl::StrAppendFormat(&out, "A: %s (%d frames, %d key frames)\n", r.a, r.frames_a,
                        r.key_frames_a);
  absl::StrAppendFormat(&out, "B: %s (%d frames, %d key frames)\n", r.b, r.frames_b,
                        r.key_frames_b);
  absl::StrAppendFormat(&out, "method %s, %s mode%s, K = %d\n", r.method, r.mode,
                        r.mode == "model" ? absl::StrCat(" (", r.model, ")") : "", r.num_clusters);
  absl::StrAppendFormat(&out, "rho = %.4f  (delta_ab %.4f, delta_aa %.4f, delta_bb %.4f)\n", r.rho,
                        r.delta_ab, r.delta_aa, r.delta_bb);
  if (r.histogram_affinity) {
    absl::StrAppendFormat(&out, "score = %.4f  (histogram affinity %.4f)\n", r.score,
                          *r.histogram_affinity);
  }
  if (r.dtw_distance) {
    absl::StrAppendFormat(&out, "%s distance = %.4f per frame of the path\n", r.aligner,
                          *r.dtw_distance);
  }
  absl::StrAppendFormat(&out, "matched frames (%s):\n", r.aligner);
  out += MatchesText(r.matched_frames, "A", "B", 40);
  out += TimingsText(r.timings_ms);
  return out;
}

nlohmann::ordered_json TrainToJson(const TrainReport& r) {
  const TrainingStats& s = r.stats;
  nlohmann::ordered_json j;
  j["method"] = r.method;
  j["out"] = r.out;
  j["bytes"] = r.bytes;
  j["format_version"] = MotionModel::kFormatVersion;
  nlohmann::ordered_json animations = nlohmann::ordered_json::array();
  for (size_t i = 0; i < r.inputs.size(); ++i) {
    animations.push_back(
        {{"path", r.inputs[i]}, {"key_frames", i < r.key_frames.size() ? r.key_frames[i] : 0}});
  }
  j["animations"] = std::move(animations);
  j["graphs"] = s.num_graphs;
  j["distinct_graphs"] = s.num_distinct_graphs;
  j["prototypes"] = s.num_prototypes;
  j["prototypes_capped"] = s.prototypes_capped;
  j["prototype_radius"] = s.prototype_radius;
  j["pca_components"] = s.pca_components;
  j["explained_variance"] = s.explained_variance;
  j["clusters_requested"] = s.num_clusters_requested;
  j["clusters"] = s.num_clusters;
  j["inertia"] = s.inertia;
  j["cluster_sizes"] = s.cluster_sizes;
  j["mean_cluster_distance"] = s.mean_cluster_distance;
  j["timings_ms"] = TimingsJson(r.timings_ms);
  return j;
}

std::string FormatTrainText(const TrainReport& r) {
  const TrainingStats& s = r.stats;
  std::string out;
  absl::StrAppendFormat(&out, "trained on %d animations, %d key-frame graphs (%d distinct)\n",
                        static_cast<int>(r.inputs.size()), s.num_graphs, s.num_distinct_graphs);
  absl::StrAppendFormat(&out, "method %s\n", r.method);
  absl::StrAppendFormat(
      &out, "prototypes %d%s", s.num_prototypes,
      s.prototypes_capped
          ? absl::StrFormat(" (k-centres of the distinct graphs, radius %g)", s.prototype_radius)
          : std::string(" (every distinct graph)"));
  absl::StrAppendFormat(&out, ", PCA r = %d (%.1f %% of the variance)\n", s.pca_components,
                        100 * s.explained_variance);
  absl::StrAppendFormat(&out, "clusters K = %d (asked %d), inertia %.4g, sizes %s\n",
                        s.num_clusters, s.num_clusters_requested, s.inertia,
                        absl::StrJoin(s.cluster_sizes, " "));
  absl::StrAppendFormat(&out, "wrote %s (%d bytes, format version %d)\n", r.out, r.bytes,
                        MotionModel::kFormatVersion);
  out += TimingsText(r.timings_ms);
  return out;
}

void SortRankResults(std::vector<RankResult>* results) {
  std::stable_sort(results->begin(), results->end(),
                   [](const RankResult& x, const RankResult& y) { return x.score > y.score; });
}

nlohmann::ordered_json RankToJson(const RankReport& r) {
  nlohmann::ordered_json j;
  j["query"] = r.query;
  j["method"] = r.method;
  j["model"] = r.model;
  j["query_key_frames"] = r.query_key_frames;
  j["clusters"] = r.num_clusters;
  nlohmann::ordered_json results = nlohmann::ordered_json::array();
  for (size_t k = 0; k < r.results.size(); ++k) {
    const RankResult& e = r.results[k];
    nlohmann::ordered_json x;
    x["rank"] = static_cast<int>(k) + 1;
    x["path"] = e.path;
    x["rho"] = e.rho;
    x["delta_ab"] = e.delta_ab;
    x["delta_aa"] = e.delta_aa;
    x["delta_bb"] = e.delta_bb;
    x["score"] = e.score;
    if (e.histogram_affinity) x["histogram_affinity"] = *e.histogram_affinity;
    x["key_frames"] = e.key_frames;
    x["matched_frames"] = MatchesJson(e.matched_frames);
    results.push_back(std::move(x));
  }
  j["results"] = std::move(results);
  j["timings_ms"] = TimingsJson(r.timings_ms);
  return j;
}

std::string FormatRankText(const RankReport& r) {
  std::string out;
  absl::StrAppendFormat(
      &out, "query %s (%d key frames), method %s, model %s, K = %d\n", r.query, r.query_key_frames,
      r.method, r.model.empty() ? std::string("trained on the corpus") : r.model, r.num_clusters);
  const bool fused = std::any_of(r.results.begin(), r.results.end(),
                                 [](const RankResult& e) { return e.histogram_affinity; });
  absl::StrAppendFormat(&out, "%4s  %7s  %9s  ", "rank", "rho", "delta_ab");
  if (fused) absl::StrAppendFormat(&out, "%7s  %9s  ", "score", "histogram");
  absl::StrAppendFormat(&out, "%5s  %s\n", "keys", "path");
  for (size_t k = 0; k < r.results.size(); ++k) {
    const RankResult& e = r.results[k];
    absl::StrAppendFormat(&out, "%4d  %7.4f  %9.4f  ", static_cast<int>(k) + 1, e.rho, e.delta_ab);
    if (fused) {
      absl::StrAppendFormat(&out, "%7.4f  %9.4f  ", e.score, e.histogram_affinity.value_or(0));
    }
    absl::StrAppendFormat(&out, "%5d  %s\n", e.key_frames, e.path);
  }
  if (!r.results.empty()) {
    absl::StrAppendFormat(&out, "best match %s, matched frames:\n", r.results[0].path);
    out += MatchesText(r.results[0].matched_frames, "query", "match", 10);
  }
  out += TimingsText(r.timings_ms);
  return out;
}

}  // namespace gallop::client
