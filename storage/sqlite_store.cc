// SqliteStore: the Store interface over SQLite (schema in migrations.cc). Invariants kept here:
// - every write runs in one BEGIN IMMEDIATE transaction on the writer connection, committed
//   only after its last statement succeeded, so a failure at any point leaves nothing behind;
// - every read of more than one statement runs in one read transaction (one WAL snapshot);
// - records are validated before the transaction starts and blobs are encoded outside the
//   writer lock, so the lock is held only for the SQL itself.
#include "storage/sqlite_store.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <utility>

#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "core/status_util.h"
#include "nlohmann/json.hpp"
#include "storage/blob_codec.h"
#include "storage/content_hash.h"
#include "storage/database_file.h"
#include "storage/sqlite_connection.h"
#include "storage/sqlite_status.h"

namespace gallop::storage {
namespace {

using internal::Connection;
using internal::Statement;
using internal::Transaction;

constexpr int kMaxPageSize = 10000;
constexpr int kMaxRequiredTags = 64;

// Column list shared by every read of an animation row; ReadAnimationRow() follows its order.
constexpr char kAnimationColumns[] =
    "id, name, frame_rate, num_frames, num_vertices, num_triangles, num_key_frames, "
    "num_temporal_segments, num_spatiotemporal_segments, content_hash, draco_bytes, "
    "created_at_us";

constexpr const char* kTables[] = {
    "animations",        "animation_tags",          "frames",     "analyses",
    "temporal_segments", "spatiotemporal_segments", "key_frames", "models",
    "label_sequences",   "strain_histograms",
};

template <typename... Parts>
absl::Status Invalid(const Parts&... parts) {
  return absl::InvalidArgumentError(absl::StrCat(parts...));
}

absl::Status AnimationNotFound(int64_t id) {
  return absl::NotFoundError(absl::StrCat("animation ", id, " not found"));
}

absl::Status ModelNotFound(int64_t version) {
  return absl::NotFoundError(absl::StrCat("model version ", version, " not found"));
}

bool IsJsonObject(const std::string& text) {
  const nlohmann::json parsed = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  return !parsed.is_discarded() && parsed.is_object();
}

std::string JsonOrEmptyObject(const std::string& text) { return text.empty() ? "{}" : text; }

std::string TimingsToJson(absl::Span<const StageTiming> timings) {
  nlohmann::json array = nlohmann::json::array();
  for (const StageTiming& t : timings) {
    array.push_back({{"stage", t.stage}, {"seconds", t.seconds}});
  }
  // `replace` instead of throwing on a stage name that is not UTF-8.
  return array.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

absl::StatusOr<std::vector<StageTiming>> TimingsFromJson(const std::string& text, int64_t id) {
  const nlohmann::json parsed = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  auto corrupt = [&] {
    return absl::DataLossError(absl::StrCat("animation ", id, ": stored timings are malformed"));
  };
  if (parsed.is_discarded() || !parsed.is_array()) return corrupt();
  std::vector<StageTiming> timings;
  for (const nlohmann::json& entry : parsed) {
    if (!entry.is_object() || !entry.contains("stage") || !entry.contains("seconds") ||
        !entry["stage"].is_string() || !entry["seconds"].is_number()) {
      return corrupt();
    }
    timings.push_back({entry["stage"].get<std::string>(), entry["seconds"].get<double>()});
  }
  return timings;
}

int64_t ToMicros(absl::Time t) { return absl::ToUnixMicros(t); }
absl::Time FromMicros(int64_t us) { return absl::FromUnixMicros(us); }

std::vector<std::string> SortedUnique(std::vector<std::string> values) {
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
  return values;
}

// ---- validation (before any SQL runs) ------------------------------------------------------

absl::Status ValidateGraph(const Graph& g, absl::string_view what) {
  if (g.kinds.size() != g.sizes.size()) {
    return Invalid(what, ": ", g.kinds.size(), " node kinds but ", g.sizes.size(), " node sizes");
  }
  for (size_t i = 0; i < g.kinds.size(); ++i) {
    if (g.kinds[i] != NodeKind::kRigid && g.kinds[i] != NodeKind::kDeformed) {
      return Invalid(what, ": node ", i, " has unknown kind ", static_cast<int>(g.kinds[i]));
    }
    if (g.sizes[i] < 0) return Invalid(what, ": node ", i, " has size ", g.sizes[i]);
  }
  const int n = g.num_nodes();
  for (size_t e = 0; e < g.edges.size(); ++e) {
    const auto [u, v] = g.edges[e];
    if (u < 0 || u >= v || v >= n) {
      return Invalid(what, ": edge ", e, " (", u, ", ", v, ") is not u < v within ", n, " nodes");
    }
    if (e > 0 && g.edges[e] <= g.edges[e - 1]) {
      return Invalid(what, ": edge ", e, " (", u, ", ", v, ") is not after the previous edge");
    }
  }
  return absl::OkStatus();
}

absl::Status ValidateLabelValues(absl::Span<const int32_t> labels, double self_score,
                                 absl::string_view what) {
  for (size_t k = 0; k < labels.size(); ++k) {
    if (labels[k] < 0) return Invalid(what, ": label ", k, " is ", labels[k]);
  }
  if (!std::isfinite(self_score) || self_score < 0) {
    return Invalid(what, ": self_score ", self_score, " is not a finite number >= 0");
  }
  return absl::OkStatus();
}

absl::Status ValidateAnalysisParts(int num_frames, int num_triangles,
                                   const AnalysisRecord& analysis,
                                   const EvolvingGraph& evolving_graph);

absl::Status ValidateNewAnimation(const NewAnimation& a) {
  if (a.name.empty()) return Invalid("name is empty");
  for (size_t i = 0; i < a.tags.size(); ++i) {
    if (a.tags[i].empty()) return Invalid("tag ", i, " is empty");
  }
  if (!std::isfinite(a.frame_rate) || a.frame_rate <= 0) {
    return Invalid("frame_rate ", a.frame_rate, " is not a finite number > 0");
  }
  if (a.frames.empty()) return Invalid("no frames");
  if (!a.content_hash.empty() &&
      (a.content_hash.size() != 64 ||
       a.content_hash.find_first_not_of("0123456789abcdef") != std::string::npos)) {
    return Invalid("content_hash '", a.content_hash, "' is not 64 lowercase hex digits");
  }
  if (a.frames.size() > static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
    return Invalid(a.frames.size(), " frames is too many");
  }
  for (size_t p = 0; p < a.frames.size(); ++p) {
    if (a.frames[p].empty()) return Invalid("frame ", p, " is empty");
  }
  const int num_frames = static_cast<int>(a.frames.size());
  if (a.num_vertices < 0) return Invalid("num_vertices ", a.num_vertices, " is negative");
  if (a.num_triangles < 1) return Invalid("num_triangles ", a.num_triangles, " is not >= 1");
  GALLOP_RETURN_IF_ERROR(
      ValidateAnalysisParts(num_frames, a.num_triangles, a.analysis, a.evolving_graph));

  if (a.labels.has_value()) {
    if (a.model_version <= 0) return Invalid("labels given without a model_version");
    if (a.labels->labels.size() != a.evolving_graph.key_frames.size()) {
      return Invalid(a.labels->labels.size(), " labels for ", a.evolving_graph.key_frames.size(),
                     " key frames");
    }
    GALLOP_RETURN_IF_ERROR(ValidateLabelValues(a.labels->labels, a.labels->self_score, "labels"));
  } else if (a.model_version != 0) {
    return Invalid("model_version ", a.model_version, " given without labels");
  }
  return absl::OkStatus();
}

// Histograms are optional; when given, rows of histogram_bins shares for the last 1 to
// frames - 1 frames (how many depends on the method's lag: ComputeStrainHistograms).
absl::Status ValidateHistograms(int num_frames, const AnalysisRecord& analysis) {
  if (analysis.histograms.empty()) return absl::OkStatus();
  const int bins = analysis.histogram_bins;
  if (bins < 1 || bins > 256) return Invalid("histogram_bins ", bins, " is outside [1, 256]");
  const size_t size = analysis.histograms.size();
  if (size % static_cast<size_t>(bins) != 0 ||
      size > static_cast<size_t>(std::max(0, num_frames - 1)) * static_cast<size_t>(bins)) {
    return Invalid(size, " histogram values are not rows of ", bins, " bins for at most ",
                   num_frames - 1, " frames");
  }
  const size_t rows = size / static_cast<size_t>(bins);
  for (size_t i = 0; i < size; ++i) {
    // A share summed triangle by triangle can pass 1 in the last bits.
    const double v = analysis.histograms[i];
    if (!(v >= 0 && v <= 1 + 1e-9)) {
      return Invalid("histogram of frame ", static_cast<size_t>(num_frames) - rows + i / bins,
                     " bin ", i % bins, " is ", v, ", outside [0, 1]");
    }
  }
  return absl::OkStatus();
}

// The analysis and evolving graph of an animation of `num_frames` frames over `num_triangles`
// triangles (the rules NewAnimation lists).
absl::Status ValidateAnalysisParts(int num_frames, int num_triangles,
                                   const AnalysisRecord& analysis,
                                   const EvolvingGraph& evolving_graph) {
  const TemporalSegmentation& t = analysis.temporal;
  if (t.boundaries.empty() || t.boundaries[0] != 0) {
    return Invalid("temporal boundaries must start at frame 0");
  }
  for (size_t k = 0; k < t.boundaries.size(); ++k) {
    if ((k > 0 && t.boundaries[k] <= t.boundaries[k - 1]) || t.boundaries[k] >= num_frames) {
      return Invalid("temporal boundary ", k, " (frame ", t.boundaries[k],
                     ") is not ascending within ", num_frames, " frames");
    }
  }
  if (t.segment_ds.size() != t.boundaries.size()) {
    return Invalid(t.boundaries.size(), " temporal boundaries but ", t.segment_ds.size(),
                   " segment_ds values");
  }

  const auto& segments = analysis.spatiotemporal.segments;
  for (size_t k = 0; k < segments.size(); ++k) {
    const SpatioTemporalSegment& s = segments[k];
    if (s.first_frame < 0 || s.first_frame > s.last_frame || s.last_frame >= num_frames) {
      return Invalid("spatio-temporal segment ", k, " spans frames [", s.first_frame, ", ",
                     s.last_frame, "], outside [0, ", num_frames - 1, "]");
    }
    for (size_t i = 0; i < s.triangles.size(); ++i) {
      if (s.triangles[i] < 0 || s.triangles[i] >= num_triangles ||
          (i > 0 && s.triangles[i] <= s.triangles[i - 1])) {
        return Invalid("spatio-temporal segment ", k, " triangle ", i, " (", s.triangles[i],
                       ") is not ascending within [0, ", num_triangles, ")");
      }
    }
    if (s.deformed_voxels < 0) {
      return Invalid("spatio-temporal segment ", k, " has ", s.deformed_voxels, " voxels");
    }
  }

  const auto& key_frames = evolving_graph.key_frames;
  if (key_frames.empty()) return Invalid("evolving graph has no key frames");
  for (size_t k = 0; k < key_frames.size(); ++k) {
    const KeyFrame& kf = key_frames[k];
    const int expected_first = k == 0 ? 0 : key_frames[k - 1].last_frame + 1;
    if (kf.first_frame != expected_first || kf.last_frame < kf.first_frame ||
        kf.last_frame >= num_frames) {
      return Invalid("key frame ", k, " spans [", kf.first_frame, ", ", kf.last_frame,
                     "]; key frames must partition frames [0, ", num_frames - 1,
                     "] in order, this one starting at ", expected_first);
    }
    const std::string what = absl::StrCat("key frame ", k, " graph");
    GALLOP_RETURN_IF_ERROR(ValidateGraph(kf.graph, what));
    for (size_t i = 0; i < kf.active_segments.size(); ++i) {
      const int32_t s = kf.active_segments[i];
      if (s < 0 || s >= static_cast<int64_t>(segments.size()) ||
          (i > 0 && s <= kf.active_segments[i - 1])) {
        return Invalid("key frame ", k, " active segment ", i, " (", s,
                       ") is not ascending within the ", segments.size(), " segments");
      }
    }
    if (!kf.node_of_triangle.empty()) {
      if (kf.node_of_triangle.size() != static_cast<size_t>(num_triangles)) {
        return Invalid("key frame ", k, " node_of_triangle has ", kf.node_of_triangle.size(),
                       " entries for ", num_triangles, " triangles");
      }
      for (size_t i = 0; i < kf.node_of_triangle.size(); ++i) {
        if (kf.node_of_triangle[i] < 0 || kf.node_of_triangle[i] >= kf.graph.num_nodes()) {
          return Invalid("key frame ", k, " triangle ", i, " maps to node ", kf.node_of_triangle[i],
                         " of ", kf.graph.num_nodes());
        }
      }
    }
  }
  if (key_frames.back().last_frame != num_frames - 1) {
    return Invalid("the last key frame ends at frame ", key_frames.back().last_frame,
                   ", not at the last frame ", num_frames - 1);
  }

  for (size_t i = 0; i < analysis.timings.size(); ++i) {
    const double s = analysis.timings[i].seconds;
    if (!std::isfinite(s) || s < 0) return Invalid("timing ", i, " is ", s, " seconds");
  }
  if (!analysis.options_json.empty() && !IsJsonObject(analysis.options_json)) {
    return Invalid("options_json is not a JSON object");
  }
  GALLOP_RETURN_IF_ERROR(ValidateHistograms(num_frames, analysis));
  return absl::OkStatus();
}

// ---- row readers ---------------------------------------------------------------------------

// The strain_histograms row whose bins are column `column` and blob column + 1, of animation
// `id` with `num_frames` frames; DATA_LOSS naming the animation when it does not fit.
absl::StatusOr<std::vector<double>> DecodeHistograms(const Statement& s, int column, int64_t id,
                                                     int num_frames) {
  const std::string what = absl::StrCat("strain histograms of animation ", id);
  GALLOP_ASSIGN_OR_RETURN(DecodedDoubleMatrix m,
                          DecodeDoubleMatrix(s.ColumnBlob(column + 1), what));
  if (m.cols != s.ColumnInt64(column) || m.rows < 1 || m.rows > num_frames - 1) {
    return absl::DataLossError(absl::StrCat(what, ": ", m.rows, " x ", m.cols, " stored, 1 to ",
                                            num_frames - 1, " rows x ", s.ColumnInt64(column),
                                            " expected"));
  }
  return std::move(m.values);
}

AnimationRecord ReadAnimationRow(const Statement& s) {
  AnimationRecord r;
  r.id = s.ColumnInt64(0);
  r.name = s.ColumnText(1);
  r.frame_rate = s.ColumnDouble(2);
  r.num_frames = static_cast<int>(s.ColumnInt64(3));
  r.num_vertices = static_cast<int>(s.ColumnInt64(4));
  r.num_triangles = static_cast<int>(s.ColumnInt64(5));
  r.num_key_frames = static_cast<int>(s.ColumnInt64(6));
  r.num_temporal_segments = static_cast<int>(s.ColumnInt64(7));
  r.num_spatiotemporal_segments = static_cast<int>(s.ColumnInt64(8));
  r.content_hash = s.ColumnText(9);
  r.draco_bytes = s.ColumnInt64(10);
  r.created_at = FromMicros(s.ColumnInt64(11));
  return r;
}

// The animation row, NOT_FOUND when absent. Call inside a read or write transaction.
absl::StatusOr<AnimationRecord> ReadAnimation(Connection& c, int64_t id) {
  AnimationRecord record;
  {
    GALLOP_ASSIGN_OR_RETURN(Statement s, c.Prepare(absl::StrCat("SELECT ", kAnimationColumns,
                                                                " FROM animations WHERE id = ?1")));
    s.Bind(1, id);
    GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return AnimationNotFound(id);
    record = ReadAnimationRow(s);
  }
  GALLOP_ASSIGN_OR_RETURN(Statement tags, c.Prepare("SELECT tag FROM animation_tags WHERE "
                                                    "animation_id = ?1 ORDER BY tag"));
  tags.Bind(1, id);
  for (;;) {
    GALLOP_ASSIGN_OR_RETURN(bool row, tags.Step());
    if (!row) break;
    record.tags.push_back(tags.ColumnText(0));
  }
  return record;
}

absl::Status RequireAnimation(Connection& c, int64_t id) {
  GALLOP_ASSIGN_OR_RETURN(Statement s, c.Prepare("SELECT 1 FROM animations WHERE id = ?1"));
  s.Bind(1, id);
  GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
  return row ? absl::OkStatus() : AnimationNotFound(id);
}

absl::Status RequireModel(Connection& c, int64_t version) {
  GALLOP_ASSIGN_OR_RETURN(Statement s, c.Prepare("SELECT 1 FROM models WHERE version = ?1"));
  s.Bind(1, version);
  GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
  return row ? absl::OkStatus() : ModelNotFound(version);
}

// The model of `version`, or the active one when `version` is nullopt.
absl::StatusOr<ModelRecord> ReadModel(Connection& c, std::optional<int64_t> version) {
  GALLOP_ASSIGN_OR_RETURN(Statement s,
                          c.Prepare(absl::StrCat("SELECT version, blob, created_at_us, "
                                                 "trained_on_animations, metadata_json, is_active "
                                                 "FROM models WHERE ",
                                                 version ? "version = ?1" : "is_active = 1")));
  if (version) s.Bind(1, *version);
  GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
  if (!row) {
    return version ? ModelNotFound(*version)
                   : absl::NotFoundError("no model is active (none has been trained yet)");
  }
  ModelRecord m;
  m.version = s.ColumnInt64(0);
  m.blob = std::string(s.ColumnBlob(1));
  m.created_at = FromMicros(s.ColumnInt64(2));
  m.trained_on_animations = s.ColumnInt64(3);
  m.metadata_json = s.ColumnText(4);
  m.is_active = s.ColumnInt64(5) != 0;
  return m;
}

// Writes (or replaces) label sequences under `version`, skipping animations that no longer
// exist. Validates each against its animation's key-frame count. Inside a write transaction.
absl::StatusOr<int64_t> WriteLabelSequences(Connection& c, int64_t version,
                                            absl::Span<const AnimationLabels> labels) {
  absl::flat_hash_set<int64_t> seen;
  for (const AnimationLabels& l : labels) {
    const std::string what = absl::StrCat("labels of animation ", l.animation_id);
    if (!seen.insert(l.animation_id).second) return Invalid(what, " given twice");
    GALLOP_RETURN_IF_ERROR(ValidateLabelValues(l.labels, l.self_score, what));
  }
  GALLOP_ASSIGN_OR_RETURN(Statement key_frames,
                          c.Prepare("SELECT num_key_frames FROM animations WHERE id = ?1"));
  GALLOP_ASSIGN_OR_RETURN(
      Statement insert,
      c.Prepare("INSERT INTO label_sequences (model_version, animation_id, labels, "
                "self_score) VALUES (?1, ?2, ?3, ?4) "
                "ON CONFLICT (model_version, animation_id) DO UPDATE SET "
                "labels = excluded.labels, self_score = excluded.self_score"));
  int64_t written = 0;
  for (const AnimationLabels& l : labels) {
    key_frames.Reset();
    key_frames.Bind(1, l.animation_id);
    GALLOP_ASSIGN_OR_RETURN(bool exists, key_frames.Step());
    if (!exists) continue;
    const int64_t expected = key_frames.ColumnInt64(0);
    if (static_cast<int64_t>(l.labels.size()) != expected) {
      return Invalid("labels of animation ", l.animation_id, ": ", l.labels.size(), " labels for ",
                     expected, " key frames");
    }
    insert.Reset();
    insert.Bind(1, version).Bind(2, l.animation_id).BindBlob(3, EncodeIntList(l.labels));
    insert.Bind(4, l.self_score);
    GALLOP_RETURN_IF_ERROR(insert.Run());
    ++written;
  }
  return written;
}

absl::Status SetActiveModel(Connection& c, int64_t version) {
  {
    // Clear first: models_single_active allows one row with is_active = 1 at any moment.
    GALLOP_ASSIGN_OR_RETURN(Statement clear,
                            c.Prepare("UPDATE models SET is_active = 0 WHERE is_active = 1"));
    GALLOP_RETURN_IF_ERROR(clear.Run());
  }
  GALLOP_ASSIGN_OR_RETURN(Statement set,
                          c.Prepare("UPDATE models SET is_active = 1 WHERE version = ?1"));
  set.Bind(1, version);
  GALLOP_RETURN_IF_ERROR(set.Run());
  if (c.changes() != 1) return ModelNotFound(version);
  return absl::OkStatus();
}

// Deletes every model version except the `keep` newest and the active one, inside the caller's
// write transaction; their label sequences go through ON DELETE CASCADE. Returns how many.
absl::StatusOr<int64_t> PruneModels(Connection& c, int keep) {
  GALLOP_ASSIGN_OR_RETURN(Statement s,
                          c.Prepare("DELETE FROM models WHERE is_active = 0 AND version NOT IN "
                                    "(SELECT version FROM models ORDER BY version DESC LIMIT ?1)"));
  s.Bind(1, keep);
  GALLOP_RETURN_IF_ERROR(s.Run());
  return c.changes();
}

// Copies the whole WAL into the database file and truncates it. UNAVAILABLE when a reader of
// another process kept it from completing within the busy timeout.
absl::Status CheckpointLog(Connection& c) {
  GALLOP_ASSIGN_OR_RETURN(Statement s, c.Prepare("PRAGMA wal_checkpoint(TRUNCATE)"));
  GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
  if (row && s.ColumnInt64(0) != 0) {
    return absl::UnavailableError("a reader of another connection kept it from completing");
  }
  return absl::OkStatus();
}

// ---- open and migrate ----------------------------------------------------------------------

absl::Status ConfigureConnection(Connection& c, bool in_memory, bool writer,
                                 int64_t max_page_count) {
  if (!in_memory && writer) {
    // Persistent in the file: set once by the writer, readers open in WAL mode afterwards.
    GALLOP_ASSIGN_OR_RETURN(std::string mode, c.QueryText("PRAGMA journal_mode = WAL"));
    if (mode != "wal") {
      return absl::FailedPreconditionError(
          absl::StrCat("cannot use a write-ahead log (journal mode is '", mode, "')"));
    }
  }
  GALLOP_RETURN_IF_ERROR(c.Exec("PRAGMA foreign_keys = ON; PRAGMA synchronous = FULL;"));
  GALLOP_ASSIGN_OR_RETURN(int64_t foreign_keys, c.QueryInt64("PRAGMA foreign_keys"));
  if (foreign_keys != 1) {
    return absl::FailedPreconditionError("this SQLite build does not enforce foreign keys");
  }
  // Readers can never write by mistake; a write there fails instead of taking the lock.
  if (!writer) GALLOP_RETURN_IF_ERROR(c.Exec("PRAGMA query_only = ON"));
  if (max_page_count > 0) {
    GALLOP_RETURN_IF_ERROR(
        c.QueryInt64(absl::StrCat("PRAGMA max_page_count = ", max_page_count)).status());
  }
  return absl::OkStatus();
}

absl::StatusOr<int> Migrate(Connection& c, const std::vector<Migration>& steps,
                            const std::string& path) {
  for (size_t i = 0; i < steps.size(); ++i) {
    if (steps[i].version != static_cast<int>(i) + 1) {
      return absl::InternalError(absl::StrCat("migration list entry ", i, " has version ",
                                              steps[i].version, ", expected ", i + 1));
    }
  }
  const int latest = steps.empty() ? 0 : steps.back().version;
  // One write transaction around the check and every step: a second process opening the same
  // file waits on the lock and then sees the migrated version.
  GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kWrite));
  GALLOP_ASSIGN_OR_RETURN(int64_t version, c.QueryInt64("PRAGMA user_version"));
  GALLOP_ASSIGN_OR_RETURN(int64_t application_id, c.QueryInt64("PRAGMA application_id"));
  GALLOP_ASSIGN_OR_RETURN(int64_t tables,
                          c.QueryInt64("SELECT COUNT(*) FROM sqlite_schema WHERE type = 'table'"));
  const bool ours = application_id == kGallopApplicationId;
  if (!ours && (version != 0 || tables != 0)) {
    return absl::FailedPreconditionError(
        absl::StrCat("'", path, "' is an SQLite database of another application (application_id ",
                     application_id, ", user_version ", version, "); refusing to modify it"));
  }
  if (version > latest) {
    return absl::FailedPreconditionError(absl::StrCat(
        "database '", path, "' has schema version ", version, ", newer than the ", latest,
        " this build knows; open it with a newer gallopd (nothing was changed)"));
  }
  for (const Migration& step : steps) {
    if (step.version <= version) continue;
    GALLOP_RETURN_IF_ERROR(
        Annotate(c.Exec(step.sql),
                 absl::StrCat("schema migration ", step.version, " (", step.description, ")")));
  }
  if (latest > version) {
    GALLOP_RETURN_IF_ERROR(c.Exec(absl::StrCat("PRAGMA user_version = ", latest)));
  }
  GALLOP_RETURN_IF_ERROR(txn.Commit());
  return latest;
}

// The per-triangle and JSON columns of an analysis, encoded before the writer lock is taken.
struct EncodedAnalysis {
  std::vector<std::string> footprints;  // per spatio-temporal segment
  std::vector<std::string> graphs;      // per key frame
  std::vector<std::string> node_maps;   // per key frame
  std::string timings_json;
  std::string options_json;
  std::string histograms;  // empty when the analysis has none
};

EncodedAnalysis EncodeAnalysis(const AnalysisRecord& analysis, const EvolvingGraph& graph) {
  EncodedAnalysis e;
  e.footprints.reserve(analysis.spatiotemporal.segments.size());
  for (const SpatioTemporalSegment& s : analysis.spatiotemporal.segments) {
    e.footprints.push_back(EncodeAscendingList(s.triangles));
  }
  e.graphs.reserve(graph.key_frames.size());
  e.node_maps.reserve(graph.key_frames.size());
  for (const KeyFrame& kf : graph.key_frames) {
    e.graphs.push_back(EncodeGraph(kf.graph, kf.active_segments));
    e.node_maps.push_back(EncodeIntList(kf.node_of_triangle));
  }
  e.timings_json = TimingsToJson(analysis.timings);
  e.options_json = JsonOrEmptyObject(analysis.options_json);
  if (!analysis.histograms.empty()) {
    const int bins = analysis.histogram_bins;
    e.histograms = EncodeDoubleMatrix(static_cast<int>(analysis.histograms.size() / bins), bins,
                                      analysis.histograms);
  }
  return e;
}

// Called before each table is written; a non-OK status aborts the write (fault injection).
using FaultHook = std::function<absl::Status(absl::string_view table)>;

// The analysis rows of animation `id` (analyses, temporal and spatio-temporal segments, key
// frames), inside the caller's write transaction; `encoded` must outlive it.
absl::Status WriteAnalysisRows(Connection& c, int64_t id, int num_frames,
                               const AnalysisRecord& analysis, const EvolvingGraph& graph,
                               const EncodedAnalysis& encoded, const FaultHook& fault) {
  const TemporalSegmentation& temporal = analysis.temporal;
  const SpatioTemporalSegmentation& st = analysis.spatiotemporal;
  const auto& segments = st.segments;
  const auto& key_frames = graph.key_frames;
  const auto& footprints = encoded.footprints;
  const auto& graphs = encoded.graphs;
  const auto& node_maps = encoded.node_maps;
  const std::string& options_json = encoded.options_json;
  const std::string& timings_json = encoded.timings_json;
  GALLOP_RETURN_IF_ERROR(fault("analyses"));
  {
    GALLOP_ASSIGN_OR_RETURN(
        Statement s,
        c.Prepare("INSERT INTO analyses (animation_id, theta1, theta2, tau_s, "
                  "min_segment_voxels, temporal_threshold, deformed_voxels, num_components, "
                  "dropped_components, dropped_voxels, degenerate_voxels, "
                  "degenerate_triangles, options_json, timings_json) "
                  "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)"));
    s.Bind(1, id).Bind(2, temporal.options.theta1).Bind(3, temporal.options.theta2);
    s.Bind(4, st.options.tau_s).Bind(5, st.options.min_segment_voxels);
    s.Bind(6, temporal.threshold).Bind(7, st.deformed_voxels).Bind(8, st.num_components);
    s.Bind(9, st.dropped_components).Bind(10, st.dropped_voxels);
    s.Bind(11, analysis.degenerate_voxels).Bind(12, analysis.degenerate_triangles);
    s.BindText(13, options_json).BindText(14, timings_json);
    GALLOP_RETURN_IF_ERROR(s.Run());
  }

  GALLOP_RETURN_IF_ERROR(fault("temporal_segments"));
  {
    GALLOP_ASSIGN_OR_RETURN(Statement s,
                            c.Prepare("INSERT INTO temporal_segments (animation_id, segment_index, "
                                      "first_frame, last_frame, ds) VALUES (?1, ?2, ?3, ?4, ?5)"));
    const auto& b = temporal.boundaries;
    for (size_t k = 0; k < b.size(); ++k) {
      const int last = k + 1 < b.size() ? b[k + 1] - 1 : num_frames - 1;
      s.Reset();
      s.Bind(1, id).Bind(2, static_cast<int64_t>(k)).Bind(3, b[k]).Bind(4, last);
      s.Bind(5, temporal.segment_ds[k]);
      GALLOP_RETURN_IF_ERROR(s.Run());
    }
  }

  GALLOP_RETURN_IF_ERROR(fault("spatiotemporal_segments"));
  {
    GALLOP_ASSIGN_OR_RETURN(
        Statement s,
        c.Prepare("INSERT INTO spatiotemporal_segments (animation_id, segment_index, "
                  "first_frame, last_frame, deformed_voxels, triangle_count, footprint) "
                  "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"));
    for (size_t k = 0; k < segments.size(); ++k) {
      s.Reset();
      s.Bind(1, id).Bind(2, static_cast<int64_t>(k)).Bind(3, segments[k].first_frame);
      s.Bind(4, segments[k].last_frame).Bind(5, segments[k].deformed_voxels);
      s.Bind(6, static_cast<int64_t>(segments[k].triangles.size()));
      s.BindBlobNoCopy(7, footprints[k]);
      GALLOP_RETURN_IF_ERROR(s.Run());
    }
  }

  GALLOP_RETURN_IF_ERROR(fault("key_frames"));
  {
    GALLOP_ASSIGN_OR_RETURN(
        Statement s,
        c.Prepare("INSERT INTO key_frames (animation_id, key_frame_index, first_frame, "
                  "last_frame, num_nodes, num_edges, graph, node_of_triangle) "
                  "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)"));
    for (size_t k = 0; k < key_frames.size(); ++k) {
      const KeyFrame& kf = key_frames[k];
      s.Reset();
      s.Bind(1, id).Bind(2, static_cast<int64_t>(k)).Bind(3, kf.first_frame);
      s.Bind(4, kf.last_frame).Bind(5, kf.graph.num_nodes()).Bind(6, kf.graph.num_edges());
      s.BindBlobNoCopy(7, graphs[k]).BindBlobNoCopy(8, node_maps[k]);
      GALLOP_RETURN_IF_ERROR(s.Run());
    }
  }

  if (!encoded.histograms.empty()) {
    GALLOP_RETURN_IF_ERROR(fault("strain_histograms"));
    GALLOP_ASSIGN_OR_RETURN(
        Statement s, c.Prepare("INSERT INTO strain_histograms (animation_id, bins, histograms) "
                               "VALUES (?1, ?2, ?3)"));
    s.Bind(1, id).Bind(2, analysis.histogram_bins).BindBlobNoCopy(3, encoded.histograms);
    GALLOP_RETURN_IF_ERROR(s.Run());
  }
  return absl::OkStatus();
}

}  // namespace

// ---- SqliteStore ---------------------------------------------------------------------------

template <typename Fn>
auto SqliteStore::WithReader(Fn&& fn) {
  if (readers_.empty()) {
    absl::MutexLock lock(&writer_mu_);
    return fn(*writer_);
  }
  Connection* connection = nullptr;
  {
    absl::MutexLock lock(&pool_mu_);
    pool_mu_.Await(absl::Condition(
        +[](std::vector<Connection*>* idle) { return !idle->empty(); }, &idle_readers_));
    connection = idle_readers_.back();
    idle_readers_.pop_back();
  }
  auto result = fn(*connection);
  absl::MutexLock lock(&pool_mu_);
  idle_readers_.push_back(connection);
  return result;
}

absl::StatusOr<std::unique_ptr<SqliteStore>> SqliteStore::Open(const std::string& path,
                                                               const SqliteStoreOptions& options) {
  if (path.empty()) return Invalid("database path is empty");
  if (options.read_connections < 0 || options.busy_timeout_ms < 0 || options.max_page_count < 0) {
    return Invalid("read_connections, busy_timeout_ms and max_page_count must be >= 0");
  }
  const bool in_memory = path == ":memory:";
  if (!in_memory) GALLOP_RETURN_IF_ERROR(internal::CreatePrivateDatabaseFile(path));

  std::unique_ptr<SqliteStore> store(new SqliteStore());
  store->path_ = path;
  GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<Connection> writer,
                          Connection::Open(path, /*create=*/true, options.busy_timeout_ms));
  const std::string where = absl::StrCat("database '", path, "'");
  GALLOP_RETURN_IF_ERROR(Annotate(
      ConfigureConnection(*writer, in_memory, /*writer=*/true, options.max_page_count), where));
  GALLOP_ASSIGN_OR_RETURN(
      store->schema_version_,
      Migrate(*writer, options.migrations.empty() ? SchemaMigrations() : options.migrations, path));
  if (!in_memory) {
    for (int i = 0; i < options.read_connections; ++i) {
      GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<Connection> reader,
                              Connection::Open(path, /*create=*/false, options.busy_timeout_ms));
      GALLOP_RETURN_IF_ERROR(Annotate(
          ConfigureConnection(*reader, in_memory, /*writer=*/false, options.max_page_count),
          where));
      store->readers_.push_back(std::move(reader));
    }
  }
  {
    absl::MutexLock lock(&store->writer_mu_);
    store->writer_ = std::move(writer);
  }
  absl::MutexLock lock(&store->pool_mu_);
  for (const auto& reader : store->readers_) store->idle_readers_.push_back(reader.get());
  return store;
}

SqliteStore::~SqliteStore() { Close().IgnoreError(); }

absl::Status SqliteStore::Close() {
  // Readers first: then no connection of this process holds the log while it is checkpointed.
  {
    absl::MutexLock lock(&pool_mu_);
    idle_readers_.clear();
  }
  readers_.clear();
  absl::MutexLock lock(&writer_mu_);
  if (writer_ == nullptr) return absl::OkStatus();
  const absl::Status checkpoint = path_ == ":memory:" ? absl::OkStatus() : CheckpointLog(*writer_);
  writer_.reset();
  if (checkpoint.ok()) return checkpoint;
  return absl::Status(
      checkpoint.code(),
      absl::StrCat("database '", path_, "': the checkpoint at close failed (", checkpoint.message(),
                   "); the write-ahead log '", path_,
                   "-wal' keeps every committed transaction and the next open applies it"));
}

absl::Status SqliteStore::InjectedFault(absl::string_view table) {
  if (fail_before_table_.empty() || fail_before_table_ != table) return absl::OkStatus();
  fail_before_table_.clear();
  return absl::InternalError(absl::StrCat("injected fault before writing to ", table));
}

void SqliteStore::FailNextInsertBeforeTableForTesting(std::string table) {
  absl::MutexLock lock(&writer_mu_);
  fail_before_table_ = std::move(table);
}

absl::StatusOr<InsertedAnimation> SqliteStore::InsertAnimation(const NewAnimation& a) {
  GALLOP_RETURN_IF_ERROR(
      Annotate(ValidateNewAnimation(a), absl::StrCat("animation '", a.name, "'")));

  // Everything per-triangle is encoded before taking the writer lock.
  const std::string hash = a.content_hash.empty() ? ContentHash(a.frames) : a.content_hash;
  int64_t draco_bytes = 0;
  for (const std::string& frame : a.frames) draco_bytes += static_cast<int64_t>(frame.size());
  const std::vector<std::string> tags = SortedUnique(a.tags);
  const auto& segments = a.analysis.spatiotemporal.segments;
  const auto& key_frames = a.evolving_graph.key_frames;
  const EncodedAnalysis encoded = EncodeAnalysis(a.analysis, a.evolving_graph);
  const TemporalSegmentation& temporal = a.analysis.temporal;
  const int num_frames = static_cast<int>(a.frames.size());

  absl::MutexLock lock(&writer_mu_);
  Connection& c = *writer_;
  // Runs with writer_mu_ held (below, inside `insert`).
  const FaultHook fault = [this](absl::string_view table)
                              ABSL_NO_THREAD_SAFETY_ANALYSIS { return InjectedFault(table); };
  auto insert = [&]() -> absl::StatusOr<InsertedAnimation> {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kWrite));
    // Checked inside the write transaction, so two concurrent uploads of the same frames
    // cannot both insert.
    {
      GALLOP_ASSIGN_OR_RETURN(Statement s,
                              c.Prepare("SELECT id FROM animations WHERE content_hash = ?1"));
      s.BindText(1, hash);
      GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
      if (row) return InsertedAnimation{s.ColumnInt64(0), /*already_existed=*/true};
    }

    GALLOP_RETURN_IF_ERROR(fault("animations"));
    int64_t id = 0;
    {
      GALLOP_ASSIGN_OR_RETURN(
          Statement s,
          c.Prepare("INSERT INTO animations (name, frame_rate, num_frames, num_vertices, "
                    "num_triangles, num_key_frames, num_temporal_segments, "
                    "num_spatiotemporal_segments, content_hash, draco_bytes, created_at_us) "
                    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)"));
      s.BindText(1, a.name).Bind(2, a.frame_rate).Bind(3, num_frames).Bind(4, a.num_vertices);
      s.Bind(5, a.num_triangles).Bind(6, static_cast<int64_t>(key_frames.size()));
      s.Bind(7, static_cast<int64_t>(temporal.boundaries.size()));
      s.Bind(8, static_cast<int64_t>(segments.size())).BindText(9, hash).Bind(10, draco_bytes);
      s.Bind(11, ToMicros(absl::Now()));
      GALLOP_RETURN_IF_ERROR(s.Run());
      id = c.last_insert_rowid();
    }

    GALLOP_RETURN_IF_ERROR(fault("animation_tags"));
    {
      GALLOP_ASSIGN_OR_RETURN(Statement s,
                              c.Prepare("INSERT INTO animation_tags (animation_id, tag) "
                                        "VALUES (?1, ?2)"));
      for (const std::string& tag : tags) {
        s.Reset();
        s.Bind(1, id).BindText(2, tag);
        GALLOP_RETURN_IF_ERROR(s.Run());
      }
    }

    GALLOP_RETURN_IF_ERROR(fault("frames"));
    {
      GALLOP_ASSIGN_OR_RETURN(Statement s,
                              c.Prepare("INSERT INTO frames (animation_id, frame_index, "
                                        "draco) VALUES (?1, ?2, ?3)"));
      for (int p = 0; p < num_frames; ++p) {
        s.Reset();
        // No copy: `a` outlives the transaction.
        s.Bind(1, id).Bind(2, p).BindBlobNoCopy(3, a.frames[p]);
        GALLOP_RETURN_IF_ERROR(s.Run());
      }
    }

    GALLOP_RETURN_IF_ERROR(
        WriteAnalysisRows(c, id, num_frames, a.analysis, a.evolving_graph, encoded, fault));

    if (a.labels.has_value()) {
      GALLOP_RETURN_IF_ERROR(fault("label_sequences"));
      // A model_version that does not exist fails the foreign key here, rolling back all of the
      // above.
      GALLOP_ASSIGN_OR_RETURN(Statement s,
                              c.Prepare("INSERT INTO label_sequences (model_version, animation_id, "
                                        "labels, self_score) VALUES (?1, ?2, ?3, ?4)"));
      s.Bind(1, a.model_version).Bind(2, id).BindBlob(3, EncodeIntList(a.labels->labels));
      s.Bind(4, a.labels->self_score);
      GALLOP_RETURN_IF_ERROR(
          Annotate(s.Run(), absl::StrCat("labels under model version ", a.model_version)));
    }

    if (a.abandoned && a.abandoned()) {
      return absl::CancelledError("the upload was abandoned before its commit; nothing stored");
    }
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return InsertedAnimation{id, /*already_existed=*/false};
  };
  absl::StatusOr<InsertedAnimation> result = insert();
  if (!result.ok()) {
    return Annotate(result.status(), absl::StrCat("insert animation '", a.name, "'"));
  }
  return result;
}

absl::StatusOr<std::optional<int64_t>> SqliteStore::FindByContentHash(
    const std::string& content_hash) {
  return WithReader([&](Connection& c) -> absl::StatusOr<std::optional<int64_t>> {
    GALLOP_ASSIGN_OR_RETURN(Statement s,
                            c.Prepare("SELECT id FROM animations WHERE content_hash = ?1"));
    s.BindText(1, content_hash);
    GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::nullopt;
    return s.ColumnInt64(0);
  });
}

absl::StatusOr<AnimationRecord> SqliteStore::GetAnimation(int64_t id) {
  return WithReader([&](Connection& c) -> absl::StatusOr<AnimationRecord> {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kRead));
    GALLOP_ASSIGN_OR_RETURN(AnimationRecord record, ReadAnimation(c, id));
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return record;
  });
}

absl::StatusOr<AnimationPage> SqliteStore::ListAnimations(const ListRequest& request) {
  if (request.page_size < 1 || request.page_size > kMaxPageSize) {
    return Invalid("page_size ", request.page_size, " is outside [1, ", kMaxPageSize, "]");
  }
  if (request.after_id < 0) return Invalid("after_id ", request.after_id, " is negative");
  const std::vector<std::string> tags = SortedUnique(request.required_tags);
  if (tags.size() > kMaxRequiredTags) {
    return Invalid(tags.size(), " required tags; at most ", kMaxRequiredTags);
  }
  // One cached statement per number of required tags (at most kMaxRequiredTags + 1).
  std::string sql = absl::StrCat("SELECT ", kAnimationColumns, " FROM animations a WHERE id > ?1");
  if (!tags.empty()) {
    absl::StrAppend(&sql,
                    " AND (SELECT COUNT(*) FROM animation_tags t WHERE t.animation_id = a.id "
                    "AND t.tag IN (");
    for (size_t i = 0; i < tags.size(); ++i) absl::StrAppend(&sql, i ? ", " : "", "?", i + 3);
    absl::StrAppend(&sql, ")) = ", tags.size());
  }
  absl::StrAppend(&sql, " ORDER BY id LIMIT ?2");

  return WithReader([&](Connection& c) -> absl::StatusOr<AnimationPage> {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kRead));
    AnimationPage page;
    {
      GALLOP_ASSIGN_OR_RETURN(Statement s, c.Prepare(sql));
      // One row more than asked tells whether another page follows.
      s.Bind(1, request.after_id).Bind(2, request.page_size + 1);
      for (size_t i = 0; i < tags.size(); ++i) s.BindText(static_cast<int>(i) + 3, tags[i]);
      for (;;) {
        GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
        if (!row) break;
        page.animations.push_back(ReadAnimationRow(s));
      }
    }
    if (page.animations.size() > static_cast<size_t>(request.page_size)) {
      page.animations.pop_back();
      page.next_after_id = page.animations.back().id;
    }
    if (!page.animations.empty()) {
      // The tags of the whole id range in one scan, merged by id (both sides ascending).
      GALLOP_ASSIGN_OR_RETURN(Statement s, c.Prepare("SELECT animation_id, tag FROM animation_tags "
                                                     "WHERE animation_id BETWEEN ?1 AND ?2 "
                                                     "ORDER BY animation_id, tag"));
      s.Bind(1, page.animations.front().id).Bind(2, page.animations.back().id);
      size_t cursor = 0;
      for (;;) {
        GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
        if (!row) break;
        const int64_t id = s.ColumnInt64(0);
        while (cursor < page.animations.size() && page.animations[cursor].id < id) ++cursor;
        if (cursor < page.animations.size() && page.animations[cursor].id == id) {
          page.animations[cursor].tags.push_back(s.ColumnText(1));
        }
      }
    }
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return page;
  });
}

absl::Status SqliteStore::DeleteAnimation(int64_t id) {
  absl::MutexLock lock(&writer_mu_);
  Connection& c = *writer_;
  GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kWrite));
  {
    // Children go through ON DELETE CASCADE.
    GALLOP_ASSIGN_OR_RETURN(Statement s, c.Prepare("DELETE FROM animations WHERE id = ?1"));
    s.Bind(1, id);
    GALLOP_RETURN_IF_ERROR(s.Run());
  }
  if (c.changes() == 0) return AnimationNotFound(id);
  return txn.Commit();
}

absl::Status SqliteStore::ReplaceAnalysis(int64_t id, const AnalysisRecord& analysis,
                                          const EvolvingGraph& evolving_graph) {
  const EncodedAnalysis encoded = EncodeAnalysis(analysis, evolving_graph);
  absl::MutexLock lock(&writer_mu_);
  Connection& c = *writer_;
  const FaultHook fault = [this](absl::string_view table)
                              ABSL_NO_THREAD_SAFETY_ANALYSIS { return InjectedFault(table); };
  auto replace = [&]() -> absl::Status {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kWrite));
    GALLOP_ASSIGN_OR_RETURN(const AnimationRecord record, ReadAnimation(c, id));
    GALLOP_RETURN_IF_ERROR(
        ValidateAnalysisParts(record.num_frames, record.num_triangles, analysis, evolving_graph));
    for (const char* table : {"label_sequences", "key_frames", "spatiotemporal_segments",
                              "temporal_segments", "strain_histograms", "analyses"}) {
      GALLOP_ASSIGN_OR_RETURN(
          Statement s, c.Prepare(absl::StrCat("DELETE FROM ", table, " WHERE animation_id = ?1")));
      s.Bind(1, id);
      GALLOP_RETURN_IF_ERROR(s.Run());
    }
    GALLOP_RETURN_IF_ERROR(
        WriteAnalysisRows(c, id, record.num_frames, analysis, evolving_graph, encoded, fault));
    {
      GALLOP_ASSIGN_OR_RETURN(
          Statement s, c.Prepare("UPDATE animations SET num_key_frames = ?2, "
                                 "num_temporal_segments = ?3, num_spatiotemporal_segments = ?4 "
                                 "WHERE id = ?1"));
      s.Bind(1, id).Bind(2, static_cast<int64_t>(evolving_graph.key_frames.size()));
      s.Bind(3, static_cast<int64_t>(analysis.temporal.boundaries.size()));
      s.Bind(4, static_cast<int64_t>(analysis.spatiotemporal.segments.size()));
      GALLOP_RETURN_IF_ERROR(s.Run());
    }
    return txn.Commit();
  };
  return Annotate(replace(), absl::StrCat("replace the analysis of animation ", id));
}

absl::StatusOr<std::vector<StoredAnalysisOptions>> SqliteStore::ListAnalysisOptions() {
  return WithReader([](Connection& c) -> absl::StatusOr<std::vector<StoredAnalysisOptions>> {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kRead));
    std::vector<StoredAnalysisOptions> rows;
    {
      GALLOP_ASSIGN_OR_RETURN(
          Statement s, c.Prepare("SELECT a.id, a.frame_rate, n.options_json FROM animations a "
                                 "JOIN analyses n ON n.animation_id = a.id ORDER BY a.id"));
      for (;;) {
        GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
        if (!row) break;
        rows.push_back({s.ColumnInt64(0), s.ColumnDouble(1), s.ColumnText(2)});
      }
    }
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return rows;
  });
}

absl::StatusOr<int64_t> SqliteStore::CountAnimations() {
  return WithReader([](Connection& c) { return c.QueryInt64("SELECT COUNT(*) FROM animations"); });
}

absl::StatusOr<std::vector<std::string>> SqliteStore::GetFrames(int64_t id) {
  return WithReader([&](Connection& c) -> absl::StatusOr<std::vector<std::string>> {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kRead));
    int64_t num_frames = 0;
    {
      GALLOP_ASSIGN_OR_RETURN(Statement s,
                              c.Prepare("SELECT num_frames FROM animations WHERE id = ?1"));
      s.Bind(1, id);
      GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
      if (!row) return AnimationNotFound(id);
      num_frames = s.ColumnInt64(0);
    }
    std::vector<std::string> frames;
    frames.reserve(static_cast<size_t>(num_frames));
    {
      GALLOP_ASSIGN_OR_RETURN(Statement s, c.Prepare("SELECT frame_index, draco FROM frames WHERE "
                                                     "animation_id = ?1 ORDER BY frame_index"));
      s.Bind(1, id);
      for (;;) {
        GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
        if (!row) break;
        if (s.ColumnInt64(0) != static_cast<int64_t>(frames.size())) {
          return absl::DataLossError(
              absl::StrCat("animation ", id, ": frame ", frames.size(), " is missing"));
        }
        frames.emplace_back(s.ColumnBlob(1));
      }
    }
    if (static_cast<int64_t>(frames.size()) != num_frames) {
      return absl::DataLossError(absl::StrCat("animation ", id, ": ", frames.size(), " of ",
                                              num_frames, " frames are stored"));
    }
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return frames;
  });
}

absl::StatusOr<std::string> SqliteStore::GetFrame(int64_t id, int frame_index) {
  return WithReader([&](Connection& c) -> absl::StatusOr<std::string> {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kRead));
    std::string frame;
    {
      GALLOP_ASSIGN_OR_RETURN(Statement s,
                              c.Prepare("SELECT draco FROM frames WHERE animation_id = ?1 "
                                        "AND frame_index = ?2"));
      s.Bind(1, id).Bind(2, frame_index);
      GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
      if (row) frame = std::string(s.ColumnBlob(0));
      if (!row) {
        GALLOP_RETURN_IF_ERROR(RequireAnimation(c, id));
        return absl::NotFoundError(absl::StrCat("animation ", id, " has no frame ", frame_index));
      }
    }
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return frame;
  });
}

absl::StatusOr<AnalysisRecord> SqliteStore::GetAnalysis(int64_t id) {
  return WithReader([&](Connection& c) -> absl::StatusOr<AnalysisRecord> {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kRead));
    AnalysisRecord r;
    TemporalSegmentation& t = r.temporal;
    SpatioTemporalSegmentation& st = r.spatiotemporal;
    {
      GALLOP_ASSIGN_OR_RETURN(
          Statement s,
          c.Prepare("SELECT a.num_frames, a.num_triangles, n.theta1, n.theta2, n.tau_s, "
                    "n.min_segment_voxels, n.temporal_threshold, n.deformed_voxels, "
                    "n.num_components, n.dropped_components, n.dropped_voxels, "
                    "n.degenerate_voxels, n.degenerate_triangles, n.options_json, n.timings_json "
                    "FROM animations a JOIN analyses n ON n.animation_id = a.id WHERE a.id = ?1"));
      s.Bind(1, id);
      GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
      if (!row) return AnimationNotFound(id);
      st.num_frames = static_cast<int>(s.ColumnInt64(0));
      st.num_triangles = static_cast<int>(s.ColumnInt64(1));
      t.options.theta1 = s.ColumnDouble(2);
      t.options.theta2 = s.ColumnDouble(3);
      st.options.tau_s = s.ColumnDouble(4);
      st.options.min_segment_voxels = s.ColumnInt64(5);
      t.threshold = s.ColumnDouble(6);
      st.deformed_voxels = s.ColumnInt64(7);
      st.num_components = static_cast<int>(s.ColumnInt64(8));
      st.dropped_components = static_cast<int>(s.ColumnInt64(9));
      st.dropped_voxels = s.ColumnInt64(10);
      r.degenerate_voxels = s.ColumnInt64(11);
      r.degenerate_triangles = static_cast<int>(s.ColumnInt64(12));
      r.options_json = s.ColumnText(13);
      GALLOP_ASSIGN_OR_RETURN(r.timings, TimingsFromJson(s.ColumnText(14), id));
    }
    {
      GALLOP_ASSIGN_OR_RETURN(Statement s,
                              c.Prepare("SELECT first_frame, ds FROM temporal_segments "
                                        "WHERE animation_id = ?1 ORDER BY segment_index"));
      s.Bind(1, id);
      for (;;) {
        GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
        if (!row) break;
        t.boundaries.push_back(static_cast<int>(s.ColumnInt64(0)));
        t.segment_ds.push_back(s.ColumnDouble(1));
      }
    }
    {
      GALLOP_ASSIGN_OR_RETURN(
          Statement s, c.Prepare("SELECT segment_index, first_frame, last_frame, deformed_voxels, "
                                 "triangle_count, footprint FROM spatiotemporal_segments "
                                 "WHERE animation_id = ?1 ORDER BY segment_index"));
      s.Bind(1, id);
      for (;;) {
        GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
        if (!row) break;
        SpatioTemporalSegment segment;
        segment.first_frame = static_cast<int>(s.ColumnInt64(1));
        segment.last_frame = static_cast<int>(s.ColumnInt64(2));
        segment.deformed_voxels = s.ColumnInt64(3);
        const std::string what =
            absl::StrCat("animation ", id, " spatio-temporal segment ", s.ColumnInt64(0));
        GALLOP_ASSIGN_OR_RETURN(segment.triangles, DecodeAscendingList(s.ColumnBlob(5), what));
        if (static_cast<int64_t>(segment.triangles.size()) != s.ColumnInt64(4)) {
          return absl::DataLossError(absl::StrCat(what, ": footprint holds ",
                                                  segment.triangles.size(), " triangles, ",
                                                  s.ColumnInt64(4), " recorded"));
        }
        st.segments.push_back(std::move(segment));
      }
    }
    {
      GALLOP_ASSIGN_OR_RETURN(Statement s,
                              c.Prepare("SELECT bins, histograms FROM strain_histograms "
                                        "WHERE animation_id = ?1"));
      s.Bind(1, id);
      GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
      if (row) {
        GALLOP_ASSIGN_OR_RETURN(r.histograms, DecodeHistograms(s, 0, id, st.num_frames));
        r.histogram_bins = static_cast<int>(s.ColumnInt64(0));
      }
    }
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return r;
  });
}

absl::StatusOr<EvolvingGraph> SqliteStore::GetEvolvingGraph(int64_t id, Detail detail) {
  return WithReader([&](Connection& c) -> absl::StatusOr<EvolvingGraph> {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kRead));
    GALLOP_RETURN_IF_ERROR(RequireAnimation(c, id));
    EvolvingGraph graph;
    {
      GALLOP_ASSIGN_OR_RETURN(Statement s,
                              c.Prepare("SELECT key_frame_index, first_frame, last_frame, "
                                        "graph, node_of_triangle FROM key_frames WHERE "
                                        "animation_id = ?1 ORDER BY key_frame_index"));
      s.Bind(1, id);
      for (;;) {
        GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
        if (!row) break;
        const std::string what = absl::StrCat("animation ", id, " key frame ", s.ColumnInt64(0));
        if (s.ColumnInt64(0) != static_cast<int64_t>(graph.key_frames.size())) {
          return absl::DataLossError(absl::StrCat("animation ", id, ": key frame ",
                                                  graph.key_frames.size(), " is missing"));
        }
        KeyFrame kf;
        kf.first_frame = static_cast<int>(s.ColumnInt64(1));
        kf.last_frame = static_cast<int>(s.ColumnInt64(2));
        GALLOP_ASSIGN_OR_RETURN(DecodedGraph decoded, DecodeGraph(s.ColumnBlob(3), what));
        kf.graph = std::move(decoded.graph);
        kf.active_segments = std::move(decoded.active_segments);
        if (detail == Detail::kFull) {
          GALLOP_ASSIGN_OR_RETURN(kf.node_of_triangle, DecodeIntList(s.ColumnBlob(4), what));
        }
        graph.key_frames.push_back(std::move(kf));
      }
    }
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return graph;
  });
}

absl::StatusOr<InsertedModel> SqliteStore::InsertModel(const NewModel& model,
                                                       absl::Span<const AnimationLabels> labels,
                                                       bool activate) {
  if (model.trained_on_animations < 0) {
    return Invalid("trained_on_animations ", model.trained_on_animations, " is negative");
  }
  if (!model.metadata_json.empty() && !IsJsonObject(model.metadata_json)) {
    return Invalid("model metadata_json is not a JSON object");
  }
  if (model.keep_versions < 0) {
    return Invalid("keep_versions ", model.keep_versions, " is not 0 (keep all) or >= 1");
  }
  absl::MutexLock lock(&writer_mu_);
  Connection& c = *writer_;
  GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kWrite));
  InsertedModel inserted;
  {
    GALLOP_ASSIGN_OR_RETURN(
        Statement s, c.Prepare("INSERT INTO models (blob, created_at_us, trained_on_animations, "
                               "metadata_json) VALUES (?1, ?2, ?3, ?4)"));
    s.BindBlobNoCopy(1, model.blob).Bind(2, ToMicros(absl::Now()));
    s.Bind(3, model.trained_on_animations).BindText(4, JsonOrEmptyObject(model.metadata_json));
    GALLOP_RETURN_IF_ERROR(s.Run());
    inserted.version = c.last_insert_rowid();
  }
  // Activated and pruned before the labels are written: the prune then spares the new active
  // version, and a failure in the labels rolls the prune back with everything else.
  if (activate) GALLOP_RETURN_IF_ERROR(SetActiveModel(c, inserted.version));
  if (model.keep_versions > 0) {
    GALLOP_ASSIGN_OR_RETURN(inserted.pruned_versions, PruneModels(c, model.keep_versions));
  }
  GALLOP_ASSIGN_OR_RETURN(inserted.labelled_animations,
                          WriteLabelSequences(c, inserted.version, labels));
  GALLOP_RETURN_IF_ERROR(txn.Commit());
  return inserted;
}

absl::Status SqliteStore::ActivateModel(int64_t version) {
  absl::MutexLock lock(&writer_mu_);
  Connection& c = *writer_;
  GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kWrite));
  GALLOP_RETURN_IF_ERROR(RequireModel(c, version));
  GALLOP_RETURN_IF_ERROR(SetActiveModel(c, version));
  return txn.Commit();
}

absl::StatusOr<ModelRecord> SqliteStore::GetActiveModel() {
  return WithReader([](Connection& c) { return ReadModel(c, std::nullopt); });
}

absl::StatusOr<ModelRecord> SqliteStore::GetModel(int64_t version) {
  if (version <= 0) return ModelNotFound(version);
  return WithReader([&](Connection& c) { return ReadModel(c, version); });
}

absl::StatusOr<int64_t> SqliteStore::PutLabelSequences(int64_t version,
                                                       absl::Span<const AnimationLabels> labels) {
  absl::MutexLock lock(&writer_mu_);
  Connection& c = *writer_;
  GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kWrite));
  GALLOP_RETURN_IF_ERROR(RequireModel(c, version));
  GALLOP_ASSIGN_OR_RETURN(int64_t written, WriteLabelSequences(c, version, labels));
  GALLOP_RETURN_IF_ERROR(txn.Commit());
  return written;
}

absl::StatusOr<std::vector<IndexedAnimation>> SqliteStore::LoadLabelSequences(int64_t version) {
  return WithReader([&](Connection& c) -> absl::StatusOr<std::vector<IndexedAnimation>> {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kRead));
    GALLOP_RETURN_IF_ERROR(RequireModel(c, version));
    std::vector<IndexedAnimation> out;
    std::vector<int64_t> expected_key_frames;
    {
      GALLOP_ASSIGN_OR_RETURN(
          Statement s, c.Prepare("SELECT a.id, a.name, a.num_frames, a.num_key_frames, l.labels, "
                                 "l.self_score FROM label_sequences l JOIN animations a ON "
                                 "a.id = l.animation_id WHERE l.model_version = ?1 "
                                 "ORDER BY l.animation_id"));
      s.Bind(1, version);
      for (;;) {
        GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
        if (!row) break;
        IndexedAnimation r;
        r.animation_id = s.ColumnInt64(0);
        r.name = s.ColumnText(1);
        r.num_frames = static_cast<int>(s.ColumnInt64(2));
        expected_key_frames.push_back(s.ColumnInt64(3));
        GALLOP_ASSIGN_OR_RETURN(
            r.labels,
            DecodeIntList(s.ColumnBlob(4), absl::StrCat("labels of animation ", r.animation_id,
                                                        " under model ", version)));
        r.self_score = s.ColumnDouble(5);
        out.push_back(std::move(r));
      }
    }
    // Tags and key-frame starts of the same animations, each in one ordered scan merged by id.
    // Ordering by l.animation_id (not the joined table's column) lets SQLite walk the primary
    // keys in order instead of sorting every row in a temporary B-tree.
    auto merge = [&](absl::string_view sql, auto&& add) -> absl::Status {
      GALLOP_ASSIGN_OR_RETURN(Statement s, c.Prepare(sql));
      s.Bind(1, version);
      size_t cursor = 0;
      for (;;) {
        GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
        if (!row) break;
        const int64_t id = s.ColumnInt64(0);
        while (cursor < out.size() && out[cursor].animation_id < id) ++cursor;
        if (cursor < out.size() && out[cursor].animation_id == id) add(out[cursor], s);
      }
      return absl::OkStatus();
    };
    GALLOP_RETURN_IF_ERROR(merge(
        "SELECT t.animation_id, t.tag FROM label_sequences l JOIN animation_tags t ON "
        "t.animation_id = l.animation_id WHERE l.model_version = ?1 ORDER BY l.animation_id, t.tag",
        [](IndexedAnimation& r, const Statement& s) { r.tags.push_back(s.ColumnText(1)); }));
    GALLOP_RETURN_IF_ERROR(
        merge("SELECT k.animation_id, k.first_frame FROM label_sequences l JOIN key_frames k ON "
              "k.animation_id = l.animation_id WHERE l.model_version = ?1 "
              "ORDER BY l.animation_id, k.key_frame_index",
              [](IndexedAnimation& r, const Statement& s) {
                r.key_frame_starts.push_back(static_cast<int32_t>(s.ColumnInt64(1)));
              }));
    absl::Status histograms_ok;
    GALLOP_RETURN_IF_ERROR(
        merge("SELECT h.animation_id, h.bins, h.histograms FROM label_sequences l JOIN "
              "strain_histograms h ON h.animation_id = l.animation_id WHERE l.model_version = ?1 "
              "ORDER BY l.animation_id",
              [&histograms_ok](IndexedAnimation& r, const Statement& s) {
                absl::StatusOr<std::vector<double>> h =
                    DecodeHistograms(s, 1, r.animation_id, r.num_frames);
                if (!h.ok()) {
                  histograms_ok.Update(h.status());
                  return;
                }
                r.histograms = *std::move(h);
                r.histogram_bins = static_cast<int>(s.ColumnInt64(1));
              }));
    GALLOP_RETURN_IF_ERROR(histograms_ok);
    for (size_t i = 0; i < out.size(); ++i) {
      const IndexedAnimation& r = out[i];
      if (static_cast<int64_t>(r.key_frame_starts.size()) != expected_key_frames[i] ||
          r.labels.size() != r.key_frame_starts.size()) {
        return absl::DataLossError(absl::StrCat("animation ", r.animation_id, ": ", r.labels.size(),
                                                " labels under model ", version, ", ",
                                                r.key_frame_starts.size(), " key frames stored, ",
                                                expected_key_frames[i], " recorded"));
      }
    }
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return out;
  });
}

absl::StatusOr<std::vector<int64_t>> SqliteStore::ListUnlabelled(int64_t version) {
  return WithReader([&](Connection& c) -> absl::StatusOr<std::vector<int64_t>> {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kRead));
    GALLOP_RETURN_IF_ERROR(RequireModel(c, version));
    std::vector<int64_t> ids;
    {
      GALLOP_ASSIGN_OR_RETURN(
          Statement s, c.Prepare("SELECT a.id FROM animations a WHERE NOT EXISTS (SELECT 1 FROM "
                                 "label_sequences l WHERE l.model_version = ?1 AND "
                                 "l.animation_id = a.id) ORDER BY a.id"));
      s.Bind(1, version);
      for (;;) {
        GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
        if (!row) break;
        ids.push_back(s.ColumnInt64(0));
      }
    }
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return ids;
  });
}

absl::StatusOr<std::map<std::string, int64_t>> SqliteStore::CountRows() {
  return WithReader([](Connection& c) -> absl::StatusOr<std::map<std::string, int64_t>> {
    GALLOP_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(c, Transaction::Mode::kRead));
    std::map<std::string, int64_t> counts;
    for (const char* table : kTables) {
      GALLOP_ASSIGN_OR_RETURN(counts[table],
                              c.QueryInt64(absl::StrCat("SELECT COUNT(*) FROM ", table)));
    }
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return counts;
  });
}

}  // namespace gallop::storage
