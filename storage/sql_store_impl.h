// Internal to storage/: the definitions of SqlStore (sql_store.h), included by the .cc of each
// backend after its connection header, which instantiates SqlStore for its Connection. Invariants:
// - every write runs in one write transaction (BeginWrite), committed only after its last
//   statement succeeded, so a failure at any point leaves nothing behind;
// - every read of more than one statement runs in one read transaction (one snapshot);
// - records are validated before the transaction starts and blobs are encoded before a
//   connection is taken, so a connection is held only for the SQL itself.
#ifndef GALLOP_STORAGE_SQL_STORE_IMPL_H_
#define GALLOP_STORAGE_SQL_STORE_IMPL_H_

#include <algorithm>
#include <functional>
#include <limits>
#include <optional>
#include <utility>

#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "core/status_util.h"
#include "storage/blob_codec.h"
#include "storage/content_hash.h"
#include "storage/migrations.h"
#include "storage/sql_store.h"
#include "storage/store_records.h"

namespace gallop::storage {
namespace internal::sql {

// ---- row readers ---------------------------------------------------------------------------

// The strain_histograms row whose bins are column `column` and blob column + 1, of animation
// `id` with `num_frames` frames; DATA_LOSS naming the animation when it does not fit.
absl::StatusOr<std::vector<double>> DecodeHistograms(const auto& s, int column, int64_t id,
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

AnimationRecord ReadAnimationRow(const auto& s) {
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
absl::StatusOr<AnimationRecord> ReadAnimation(auto& c, int64_t id) {
  AnimationRecord record;
  {
    GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare(absl::StrCat("SELECT ", kAnimationColumns,
                                                           " FROM animations WHERE id = ?1")));
    s.Bind(1, id);
    GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return AnimationNotFound(id);
    record = ReadAnimationRow(s);
  }
  GALLOP_ASSIGN_OR_RETURN(auto tags, c.Prepare("SELECT tag FROM animation_tags WHERE "
                                               "animation_id = ?1 ORDER BY tag"));
  tags.Bind(1, id);
  for (;;) {
    GALLOP_ASSIGN_OR_RETURN(bool row, tags.Step());
    if (!row) break;
    record.tags.push_back(tags.ColumnText(0));
  }
  return record;
}

// Inserts the tag rows of animation `id` (`tags` sorted, unique). Inside a write transaction.
absl::Status WriteTags(auto& c, int64_t id, absl::Span<const std::string> tags) {
  GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("INSERT INTO animation_tags (animation_id, tag) "
                                            "VALUES (?1, ?2)"));
  for (const std::string& tag : tags) {
    s.Reset();
    s.Bind(1, id).BindText(2, tag);
    GALLOP_RETURN_IF_ERROR(s.Run());
  }
  return absl::OkStatus();
}

absl::Status RequireAnimation(auto& c, int64_t id) {
  GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("SELECT 1 FROM animations WHERE id = ?1"));
  s.Bind(1, id);
  GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
  return row ? absl::OkStatus() : AnimationNotFound(id);
}

absl::Status RequireModel(auto& c, int64_t version) {
  GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("SELECT 1 FROM models WHERE version = ?1"));
  s.Bind(1, version);
  GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
  return row ? absl::OkStatus() : ModelNotFound(version);
}

// The model of `version`, or the active one when `version` is nullopt.
absl::StatusOr<ModelRecord> ReadModel(auto& c, std::optional<int64_t> version) {
  GALLOP_ASSIGN_OR_RETURN(auto s,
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
absl::StatusOr<int64_t> WriteLabelSequences(auto& c, int64_t version,
                                            absl::Span<const AnimationLabels> labels) {
  absl::flat_hash_set<int64_t> seen;
  for (const AnimationLabels& l : labels) {
    const std::string what = absl::StrCat("labels of animation ", l.animation_id);
    if (!seen.insert(l.animation_id).second) return Invalid(what, " given twice");
    GALLOP_RETURN_IF_ERROR(ValidateLabelValues(l.labels, l.self_score, what));
  }
  GALLOP_ASSIGN_OR_RETURN(auto key_frames,
                          c.Prepare("SELECT num_key_frames FROM animations WHERE id = ?1"));
  GALLOP_ASSIGN_OR_RETURN(
      auto insert, c.Prepare("INSERT INTO label_sequences (model_version, animation_id, labels, "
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

absl::Status SetActiveModel(auto& c, int64_t version) {
  {
    // Clear first: models_single_active allows one row with is_active = 1 at any moment.
    GALLOP_ASSIGN_OR_RETURN(auto clear,
                            c.Prepare("UPDATE models SET is_active = 0 WHERE is_active = 1"));
    GALLOP_RETURN_IF_ERROR(clear.Run());
  }
  GALLOP_ASSIGN_OR_RETURN(auto set,
                          c.Prepare("UPDATE models SET is_active = 1 WHERE version = ?1"));
  set.Bind(1, version);
  GALLOP_RETURN_IF_ERROR(set.Run());
  if (c.changes() != 1) return ModelNotFound(version);
  return absl::OkStatus();
}

// Deletes every model version except the `keep` newest and the active one, inside the caller's
// write transaction; their label sequences go through ON DELETE CASCADE. Returns how many.
absl::StatusOr<int64_t> PruneModels(auto& c, int keep) {
  GALLOP_ASSIGN_OR_RETURN(auto s,
                          c.Prepare("DELETE FROM models WHERE is_active = 0 AND version NOT IN "
                                    "(SELECT version FROM models ORDER BY version DESC LIMIT ?1)"));
  s.Bind(1, keep);
  GALLOP_RETURN_IF_ERROR(s.Run());
  return c.changes();
}

// Called before each table is written; a non-OK status aborts the write (fault injection).
using FaultHook = std::function<absl::Status(absl::string_view table)>;

// The analysis rows of animation `id` (analyses, temporal and spatio-temporal segments, key
// frames), inside the caller's write transaction; `encoded` must outlive it.
absl::Status WriteAnalysisRows(auto& c, int64_t id, int num_frames, const AnalysisRecord& analysis,
                               const EvolvingGraph& graph, const EncodedAnalysis& encoded,
                               const FaultHook& fault) {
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
        auto s,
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
    GALLOP_ASSIGN_OR_RETURN(auto s,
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
        auto s, c.Prepare("INSERT INTO spatiotemporal_segments (animation_id, segment_index, "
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
        auto s, c.Prepare("INSERT INTO key_frames (animation_id, key_frame_index, first_frame, "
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
        auto s, c.Prepare("INSERT INTO strain_histograms (animation_id, bins, histograms) "
                          "VALUES (?1, ?2, ?3)"));
    s.Bind(1, id).Bind(2, analysis.histogram_bins).BindBlobNoCopy(3, encoded.histograms);
    GALLOP_RETURN_IF_ERROR(s.Run());
  }
  return absl::OkStatus();
}

// Appends `kind` of `subject` to the change log inside the caller's write transaction, and has
// the backend announce its seq once the transaction commits (NotifyChange, found by
// argument-dependent lookup: PostgreSQL's NOTIFY, nothing on SQLite).
absl::Status RecordChange(auto& c, ChangeKind kind, int64_t subject) {
  int64_t seq = 0;
  {
    GALLOP_ASSIGN_OR_RETURN(
        auto s, c.Prepare("INSERT INTO changes (kind, subject) VALUES (?1, ?2) RETURNING seq"));
    s.BindText(1, ChangeKindName(kind)).Bind(2, subject);
    GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return absl::InternalError("INSERT INTO changes returned no seq");
    seq = s.ColumnInt64(0);
  }
  return NotifyChange(c, seq);
}

// The index entries of the animations with ids in [first_id, last_id] labelled under
// `version`, ascending id, inside the caller's read transaction.
absl::StatusOr<std::vector<IndexedAnimation>> ReadIndexed(auto& c, int64_t version,
                                                          int64_t first_id, int64_t last_id) {
  GALLOP_RETURN_IF_ERROR(RequireModel(c, version));
  std::vector<IndexedAnimation> out;
  std::vector<int64_t> expected_key_frames;
  {
    GALLOP_ASSIGN_OR_RETURN(
        auto s, c.Prepare("SELECT a.id, a.name, a.num_frames, a.num_key_frames, l.labels, "
                          "l.self_score, a.frame_rate FROM label_sequences l JOIN animations a ON "
                          "a.id = l.animation_id WHERE l.model_version = ?1 "
                          "AND l.animation_id BETWEEN ?2 AND ?3 ORDER BY l.animation_id"));
    s.Bind(1, version).Bind(2, first_id).Bind(3, last_id);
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
      r.frame_rate = s.ColumnDouble(6);
      out.push_back(std::move(r));
    }
  }
  // Tags and key-frame starts of the same animations, each in one ordered scan merged by id.
  // Ordering by l.animation_id (not the joined table's column) lets SQLite walk the primary
  // keys in order instead of sorting every row in a temporary B-tree.
  auto merge = [&](absl::string_view sql, auto&& add) -> absl::Status {
    GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare(sql));
    s.Bind(1, version).Bind(2, first_id).Bind(3, last_id);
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
  GALLOP_RETURN_IF_ERROR(
      merge("SELECT t.animation_id, t.tag FROM label_sequences l JOIN animation_tags t ON "
            "t.animation_id = l.animation_id WHERE l.model_version = ?1 AND "
            "l.animation_id BETWEEN ?2 AND ?3 ORDER BY l.animation_id, t.tag",
            [](IndexedAnimation& r, const auto& s) { r.tags.push_back(s.ColumnText(1)); }));
  GALLOP_RETURN_IF_ERROR(
      merge("SELECT k.animation_id, k.first_frame FROM label_sequences l JOIN key_frames k ON "
            "k.animation_id = l.animation_id WHERE l.model_version = ?1 "
            "AND l.animation_id BETWEEN ?2 AND ?3 ORDER BY l.animation_id, k.key_frame_index",
            [](IndexedAnimation& r, const auto& s) {
              r.key_frame_starts.push_back(static_cast<int32_t>(s.ColumnInt64(1)));
            }));
  absl::Status histograms_ok;
  GALLOP_RETURN_IF_ERROR(
      merge("SELECT h.animation_id, h.bins, h.histograms FROM label_sequences l JOIN "
            "strain_histograms h ON h.animation_id = l.animation_id WHERE l.model_version = ?1 "
            "AND l.animation_id BETWEEN ?2 AND ?3 ORDER BY l.animation_id",
            [&histograms_ok](IndexedAnimation& r, const auto& s) {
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
  return out;
}

// Runs, inside the caller's write transaction on `c`, every step of `steps` newer than the
// stored `version`, then `set_version_sql` followed by the latest version number. Returns the
// latest version. INTERNAL when `steps` are not numbered 1, 2, ...; FAILED_PRECONDITION (nothing
// run) when `version` is newer than every step, `database` naming the database in the message.
absl::StatusOr<int> ApplyMigrations(auto& c, const std::vector<Migration>& steps, int64_t version,
                                    absl::string_view database, absl::string_view set_version_sql) {
  for (size_t i = 0; i < steps.size(); ++i) {
    if (steps[i].version != static_cast<int>(i) + 1) {
      return absl::InternalError(absl::StrCat("migration list entry ", i, " has version ",
                                              steps[i].version, ", expected ", i + 1));
    }
  }
  const int latest = steps.empty() ? 0 : steps.back().version;
  if (version > latest) {
    return absl::FailedPreconditionError(
        absl::StrCat(database, " has schema version ", version, ", newer than the ", latest,
                     " this build knows; open it with a newer gallopd (nothing was changed)"));
  }
  for (const Migration& step : steps) {
    if (step.version <= version) continue;
    GALLOP_RETURN_IF_ERROR(
        Annotate(c.Exec(step.sql),
                 absl::StrCat("schema migration ", step.version, " (", step.description, ")")));
  }
  if (latest > version) GALLOP_RETURN_IF_ERROR(c.Exec(absl::StrCat(set_version_sql, latest)));
  return latest;
}

}  // namespace internal::sql

using namespace internal;       // NOLINT(google-build-using-namespace): store_records.h
using namespace internal::sql;  // NOLINT(google-build-using-namespace)

template <typename Connection>
absl::Status SqlStore<Connection>::InjectedFault(absl::string_view table) {
  absl::MutexLock lock(&fault_mu_);
  if (fail_before_table_.empty() || fail_before_table_ != table) return absl::OkStatus();
  fail_before_table_.clear();
  return absl::InternalError(absl::StrCat("injected fault before writing to ", table));
}

template <typename Connection>
void SqlStore<Connection>::FailNextInsertBeforeTableForTesting(std::string table) {
  absl::MutexLock lock(&fault_mu_);
  fail_before_table_ = std::move(table);
}

template <typename Connection>
absl::StatusOr<InsertedAnimation> SqlStore<Connection>::InsertAnimation(const NewAnimation& a) {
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

  const FaultHook fault = [this](absl::string_view table) { return InjectedFault(table); };
  // The lease ends with the lambda, before a lost race is looked up.
  auto insert = [&]() -> absl::StatusOr<InsertedAnimation> {
    Lease lease = Writer();
    Connection& c = *lease;
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginWrite(c));
    // Checked inside the write transaction, so two concurrent uploads of the same frames
    // cannot both insert.
    {
      GALLOP_ASSIGN_OR_RETURN(auto s,
                              c.Prepare("SELECT id FROM animations WHERE content_hash = ?1"));
      s.BindText(1, hash);
      GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
      if (row) return InsertedAnimation{s.ColumnInt64(0), /*already_existed=*/true};
    }

    GALLOP_RETURN_IF_ERROR(fault("animations"));
    int64_t id = 0;
    {
      GALLOP_ASSIGN_OR_RETURN(
          auto s,
          c.Prepare("INSERT INTO animations (name, frame_rate, num_frames, num_vertices, "
                    "num_triangles, num_key_frames, num_temporal_segments, "
                    "num_spatiotemporal_segments, content_hash, draco_bytes, created_at_us) "
                    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11) RETURNING id"));
      s.BindText(1, a.name).Bind(2, a.frame_rate).Bind(3, num_frames).Bind(4, a.num_vertices);
      s.Bind(5, a.num_triangles).Bind(6, static_cast<int64_t>(key_frames.size()));
      s.Bind(7, static_cast<int64_t>(temporal.boundaries.size()));
      s.Bind(8, static_cast<int64_t>(segments.size())).BindText(9, hash).Bind(10, draco_bytes);
      s.Bind(11, ToMicros(absl::Now()));
      GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
      if (!row) return absl::InternalError("INSERT INTO animations returned no id");
      id = s.ColumnInt64(0);
    }

    GALLOP_RETURN_IF_ERROR(fault("animation_tags"));
    GALLOP_RETURN_IF_ERROR(WriteTags(c, id, tags));

    GALLOP_RETURN_IF_ERROR(fault("frames"));
    {
      GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("INSERT INTO frames (animation_id, frame_index, "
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
      GALLOP_ASSIGN_OR_RETURN(auto s,
                              c.Prepare("INSERT INTO label_sequences (model_version, animation_id, "
                                        "labels, self_score) VALUES (?1, ?2, ?3, ?4)"));
      s.Bind(1, a.model_version).Bind(2, id).BindBlob(3, EncodeIntList(a.labels->labels));
      s.Bind(4, a.labels->self_score);
      GALLOP_RETURN_IF_ERROR(
          Annotate(s.Run(), absl::StrCat("labels under model version ", a.model_version)));
    }

    GALLOP_RETURN_IF_ERROR(RecordChange(c, ChangeKind::kInsert, id));
    if (a.abandoned && a.abandoned()) {
      return absl::CancelledError("the upload was abandoned before its commit; nothing stored");
    }
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return InsertedAnimation{id, /*already_existed=*/false};
  };
  absl::StatusOr<InsertedAnimation> result = insert();
  if (absl::IsAlreadyExists(result.status())) {
    // Another process committed the same frames between the check above and the insert (the
    // unique content_hash constraint refused the second row): report that one, as for a
    // duplicate found by the check.
    absl::StatusOr<std::optional<int64_t>> existing = FindByContentHash(hash);
    if (existing.ok() && existing->has_value()) {
      return InsertedAnimation{**existing, /*already_existed=*/true};
    }
  }
  if (!result.ok()) {
    return Annotate(result.status(), absl::StrCat("insert animation '", a.name, "'"));
  }
  return result;
}

template <typename Connection>
absl::StatusOr<std::optional<int64_t>> SqlStore<Connection>::FindByContentHash(
    const std::string& content_hash) {
  return WithReader([&](auto& c) -> absl::StatusOr<std::optional<int64_t>> {
    GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("SELECT id FROM animations WHERE content_hash = ?1"));
    s.BindText(1, content_hash);
    GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return std::nullopt;
    return s.ColumnInt64(0);
  });
}

template <typename Connection>
absl::StatusOr<AnimationRecord> SqlStore<Connection>::GetAnimation(int64_t id) {
  return WithReader([&](auto& c) -> absl::StatusOr<AnimationRecord> {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginRead(c));
    GALLOP_ASSIGN_OR_RETURN(AnimationRecord record, ReadAnimation(c, id));
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return record;
  });
}

template <typename Connection>
absl::StatusOr<AnimationPage> SqlStore<Connection>::ListAnimations(const ListRequest& request) {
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

  return WithReader([&](auto& c) -> absl::StatusOr<AnimationPage> {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginRead(c));
    AnimationPage page;
    {
      GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare(sql));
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
      GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("SELECT animation_id, tag FROM animation_tags "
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

template <typename Connection>
absl::Status SqlStore<Connection>::DeleteAnimation(int64_t id) {
  Lease lease = Writer();
  Connection& c = *lease;
  GALLOP_ASSIGN_OR_RETURN(auto txn, BeginWrite(c));
  {
    // Children go through ON DELETE CASCADE.
    GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("DELETE FROM animations WHERE id = ?1"));
    s.Bind(1, id);
    GALLOP_RETURN_IF_ERROR(s.Run());
  }
  if (c.changes() == 0) return AnimationNotFound(id);
  GALLOP_RETURN_IF_ERROR(RecordChange(c, ChangeKind::kDelete, id));
  return txn.Commit();
}

template <typename Connection>
absl::StatusOr<AnimationRecord> SqlStore<Connection>::UpdateAnimation(
    int64_t id, const AnimationUpdate& update) {
  GALLOP_RETURN_IF_ERROR(
      Annotate(ValidateAnimationUpdate(update), absl::StrCat("update animation ", id)));
  std::optional<std::vector<std::string>> tags;
  if (update.tags.has_value()) tags = SortedUnique(*update.tags);
  Lease lease = Writer();
  Connection& c = *lease;
  GALLOP_ASSIGN_OR_RETURN(auto txn, BeginWrite(c));
  GALLOP_RETURN_IF_ERROR(RequireAnimation(c, id));
  if (update.name.has_value()) {
    GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("UPDATE animations SET name = ?2 WHERE id = ?1"));
    s.Bind(1, id).BindText(2, *update.name);
    GALLOP_RETURN_IF_ERROR(s.Run());
  }
  if (tags.has_value()) {
    {
      GALLOP_ASSIGN_OR_RETURN(auto s,
                              c.Prepare("DELETE FROM animation_tags WHERE animation_id = ?1"));
      s.Bind(1, id);
      GALLOP_RETURN_IF_ERROR(s.Run());
    }
    GALLOP_RETURN_IF_ERROR(WriteTags(c, id, *tags));
  }
  GALLOP_ASSIGN_OR_RETURN(AnimationRecord record, ReadAnimation(c, id));
  GALLOP_RETURN_IF_ERROR(RecordChange(c, ChangeKind::kMetadata, id));
  GALLOP_RETURN_IF_ERROR(txn.Commit());
  return record;
}

template <typename Connection>
absl::Status SqlStore<Connection>::ReplaceAnalysis(int64_t id, const AnalysisRecord& analysis,
                                                   const EvolvingGraph& evolving_graph) {
  const EncodedAnalysis encoded = EncodeAnalysis(analysis, evolving_graph);
  Lease lease = Writer();
  Connection& c = *lease;
  const FaultHook fault = [this](absl::string_view table) { return InjectedFault(table); };
  auto replace = [&]() -> absl::Status {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginWrite(c));
    GALLOP_ASSIGN_OR_RETURN(const AnimationRecord record, ReadAnimation(c, id));
    GALLOP_RETURN_IF_ERROR(
        ValidateAnalysisParts(record.num_frames, record.num_triangles, analysis, evolving_graph));
    for (const char* table : {"label_sequences", "key_frames", "spatiotemporal_segments",
                              "temporal_segments", "strain_histograms", "analyses"}) {
      GALLOP_ASSIGN_OR_RETURN(
          auto s, c.Prepare(absl::StrCat("DELETE FROM ", table, " WHERE animation_id = ?1")));
      s.Bind(1, id);
      GALLOP_RETURN_IF_ERROR(s.Run());
    }
    GALLOP_RETURN_IF_ERROR(
        WriteAnalysisRows(c, id, record.num_frames, analysis, evolving_graph, encoded, fault));
    {
      GALLOP_ASSIGN_OR_RETURN(
          auto s, c.Prepare("UPDATE animations SET num_key_frames = ?2, "
                            "num_temporal_segments = ?3, num_spatiotemporal_segments = ?4 "
                            "WHERE id = ?1"));
      s.Bind(1, id).Bind(2, static_cast<int64_t>(evolving_graph.key_frames.size()));
      s.Bind(3, static_cast<int64_t>(analysis.temporal.boundaries.size()));
      s.Bind(4, static_cast<int64_t>(analysis.spatiotemporal.segments.size()));
      GALLOP_RETURN_IF_ERROR(s.Run());
    }
    GALLOP_RETURN_IF_ERROR(RecordChange(c, ChangeKind::kAnalysis, id));
    return txn.Commit();
  };
  return Annotate(replace(), absl::StrCat("replace the analysis of animation ", id));
}

template <typename Connection>
absl::StatusOr<std::vector<StoredAnalysisOptions>> SqlStore<Connection>::ListAnalysisOptions() {
  return WithReader([](auto& c) -> absl::StatusOr<std::vector<StoredAnalysisOptions>> {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginRead(c));
    std::vector<StoredAnalysisOptions> rows;
    {
      GALLOP_ASSIGN_OR_RETURN(
          auto s, c.Prepare("SELECT a.id, a.frame_rate, n.options_json FROM animations a "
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

template <typename Connection>
absl::StatusOr<int64_t> SqlStore<Connection>::CountAnimations() {
  return WithReader([](auto& c) { return c.QueryInt64("SELECT COUNT(*) FROM animations"); });
}

template <typename Connection>
absl::StatusOr<std::vector<std::string>> SqlStore<Connection>::GetFrames(int64_t id) {
  return WithReader([&](auto& c) -> absl::StatusOr<std::vector<std::string>> {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginRead(c));
    int64_t num_frames = 0;
    {
      GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("SELECT num_frames FROM animations WHERE id = ?1"));
      s.Bind(1, id);
      GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
      if (!row) return AnimationNotFound(id);
      num_frames = s.ColumnInt64(0);
    }
    std::vector<std::string> frames;
    frames.reserve(static_cast<size_t>(num_frames));
    {
      GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("SELECT frame_index, draco FROM frames WHERE "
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

template <typename Connection>
absl::StatusOr<std::string> SqlStore<Connection>::GetFrame(int64_t id, int frame_index) {
  return WithReader([&](auto& c) -> absl::StatusOr<std::string> {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginRead(c));
    std::string frame;
    {
      GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("SELECT draco FROM frames WHERE animation_id = ?1 "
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

template <typename Connection>
absl::StatusOr<AnalysisRecord> SqlStore<Connection>::GetAnalysis(int64_t id) {
  return WithReader([&](auto& c) -> absl::StatusOr<AnalysisRecord> {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginRead(c));
    AnalysisRecord r;
    TemporalSegmentation& t = r.temporal;
    SpatioTemporalSegmentation& st = r.spatiotemporal;
    {
      GALLOP_ASSIGN_OR_RETURN(
          auto s,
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
      GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("SELECT first_frame, ds FROM temporal_segments "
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
          auto s, c.Prepare("SELECT segment_index, first_frame, last_frame, deformed_voxels, "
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
      GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("SELECT bins, histograms FROM strain_histograms "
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

template <typename Connection>
absl::StatusOr<EvolvingGraph> SqlStore<Connection>::GetEvolvingGraph(int64_t id, Detail detail) {
  return WithReader([&](auto& c) -> absl::StatusOr<EvolvingGraph> {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginRead(c));
    GALLOP_RETURN_IF_ERROR(RequireAnimation(c, id));
    EvolvingGraph graph;
    {
      GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("SELECT key_frame_index, first_frame, last_frame, "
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

template <typename Connection>
absl::StatusOr<InsertedModel> SqlStore<Connection>::InsertModel(
    const NewModel& model, absl::Span<const AnimationLabels> labels, bool activate) {
  GALLOP_RETURN_IF_ERROR(ValidateNewModel(model));
  Lease lease = Writer();
  Connection& c = *lease;
  GALLOP_ASSIGN_OR_RETURN(auto txn, BeginWrite(c));
  InsertedModel inserted;
  {
    GALLOP_ASSIGN_OR_RETURN(
        auto s, c.Prepare("INSERT INTO models (blob, created_at_us, trained_on_animations, "
                          "metadata_json) VALUES (?1, ?2, ?3, ?4) RETURNING version"));
    s.BindBlobNoCopy(1, model.blob).Bind(2, ToMicros(absl::Now()));
    s.Bind(3, model.trained_on_animations).BindText(4, JsonOrEmptyObject(model.metadata_json));
    GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
    if (!row) return absl::InternalError("INSERT INTO models returned no version");
    inserted.version = s.ColumnInt64(0);
  }
  // Activated and pruned before the labels are written: the prune then spares the new active
  // version, and a failure in the labels rolls the prune back with everything else.
  if (activate) GALLOP_RETURN_IF_ERROR(SetActiveModel(c, inserted.version));
  if (model.keep_versions > 0) {
    GALLOP_ASSIGN_OR_RETURN(inserted.pruned_versions, PruneModels(c, model.keep_versions));
  }
  GALLOP_ASSIGN_OR_RETURN(inserted.labelled_animations,
                          WriteLabelSequences(c, inserted.version, labels));
  if (activate) GALLOP_RETURN_IF_ERROR(RecordChange(c, ChangeKind::kModel, inserted.version));
  GALLOP_RETURN_IF_ERROR(txn.Commit());
  return inserted;
}

template <typename Connection>
absl::Status SqlStore<Connection>::ActivateModel(int64_t version) {
  Lease lease = Writer();
  Connection& c = *lease;
  GALLOP_ASSIGN_OR_RETURN(auto txn, BeginWrite(c));
  GALLOP_RETURN_IF_ERROR(RequireModel(c, version));
  GALLOP_RETURN_IF_ERROR(SetActiveModel(c, version));
  GALLOP_RETURN_IF_ERROR(RecordChange(c, ChangeKind::kModel, version));
  return txn.Commit();
}

template <typename Connection>
absl::StatusOr<ModelRecord> SqlStore<Connection>::GetActiveModel() {
  return WithReader([](auto& c) { return ReadModel(c, std::nullopt); });
}

template <typename Connection>
absl::StatusOr<ModelRecord> SqlStore<Connection>::GetModel(int64_t version) {
  if (version <= 0) return ModelNotFound(version);
  return WithReader([&](auto& c) { return ReadModel(c, version); });
}

template <typename Connection>
absl::StatusOr<int64_t> SqlStore<Connection>::PutLabelSequences(
    int64_t version, absl::Span<const AnimationLabels> labels) {
  Lease lease = Writer();
  Connection& c = *lease;
  GALLOP_ASSIGN_OR_RETURN(auto txn, BeginWrite(c));
  GALLOP_RETURN_IF_ERROR(RequireModel(c, version));
  GALLOP_ASSIGN_OR_RETURN(int64_t written, WriteLabelSequences(c, version, labels));
  GALLOP_RETURN_IF_ERROR(txn.Commit());
  return written;
}

template <typename Connection>
absl::StatusOr<std::vector<IndexedAnimation>> SqlStore<Connection>::LoadLabelSequences(
    int64_t version) {
  return WithReader([&](auto& c) -> absl::StatusOr<std::vector<IndexedAnimation>> {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginRead(c));
    GALLOP_ASSIGN_OR_RETURN(std::vector<IndexedAnimation> out,
                            ReadIndexed(c, version, 1, std::numeric_limits<int64_t>::max()));
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    return out;
  });
}

template <typename Connection>
absl::StatusOr<std::optional<IndexedAnimation>> SqlStore<Connection>::LoadLabelSequence(
    int64_t version, int64_t id) {
  return WithReader([&](auto& c) -> absl::StatusOr<std::optional<IndexedAnimation>> {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginRead(c));
    GALLOP_ASSIGN_OR_RETURN(std::vector<IndexedAnimation> out, ReadIndexed(c, version, id, id));
    GALLOP_RETURN_IF_ERROR(txn.Commit());
    if (out.empty()) return std::nullopt;
    return std::move(out.front());
  });
}

template <typename Connection>
absl::StatusOr<std::vector<Change>> SqlStore<Connection>::ChangesSince(int64_t after_seq,
                                                                       int limit) {
  if (after_seq < 0) return Invalid("after_seq ", after_seq, " is negative");
  if (limit < 1 || limit > kMaxPageSize) {
    return Invalid("limit ", limit, " is outside [1, ", kMaxPageSize, "]");
  }
  return WithReader([&](auto& c) -> absl::StatusOr<std::vector<Change>> {
    GALLOP_ASSIGN_OR_RETURN(auto s, c.Prepare("SELECT seq, kind, subject FROM changes WHERE "
                                              "seq > ?1 ORDER BY seq LIMIT ?2"));
    s.Bind(1, after_seq).Bind(2, limit);
    std::vector<Change> changes;
    for (;;) {
      GALLOP_ASSIGN_OR_RETURN(bool row, s.Step());
      if (!row) break;
      GALLOP_ASSIGN_OR_RETURN(const ChangeKind kind, ParseChangeKind(s.ColumnText(1)));
      changes.push_back({s.ColumnInt64(0), kind, s.ColumnInt64(2)});
    }
    return changes;
  });
}

template <typename Connection>
absl::StatusOr<std::unique_ptr<TrainingLock>> SqlStore<Connection>::TryLockTraining() {
  // Releases the in-process flag after the backend's lock (declared first, destroyed last).
  class Held final : public TrainingLock {
   public:
    Held(SqlStore* store, std::unique_ptr<TrainingLock> across)
        : store_(store), across_(std::move(across)) {}
    ~Held() override {
      across_.reset();
      absl::MutexLock lock(&store_->training_mu_);
      store_->training_locked_ = false;
    }

   private:
    SqlStore* store_;
    std::unique_ptr<TrainingLock> across_;
  };
  {
    absl::MutexLock lock(&training_mu_);
    if (training_locked_) {
      return absl::AbortedError("a training is in progress in this process");
    }
    training_locked_ = true;
  }
  absl::StatusOr<std::unique_ptr<TrainingLock>> across = LockTrainingAcrossProcesses();
  if (!across.ok()) {
    absl::MutexLock lock(&training_mu_);
    training_locked_ = false;
    return across.status();
  }
  return std::make_unique<Held>(this, *std::move(across));
}

template <typename Connection>
absl::StatusOr<int64_t> SqlStore<Connection>::LatestChange() {
  return WithReader(
      [](auto& c) { return c.QueryInt64("SELECT COALESCE(MAX(seq), 0) FROM changes"); });
}

template <typename Connection>
absl::StatusOr<std::vector<int64_t>> SqlStore<Connection>::ListUnlabelled(int64_t version) {
  return WithReader([&](auto& c) -> absl::StatusOr<std::vector<int64_t>> {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginRead(c));
    GALLOP_RETURN_IF_ERROR(RequireModel(c, version));
    std::vector<int64_t> ids;
    {
      GALLOP_ASSIGN_OR_RETURN(
          auto s, c.Prepare("SELECT a.id FROM animations a WHERE NOT EXISTS (SELECT 1 FROM "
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

template <typename Connection>
absl::StatusOr<std::map<std::string, int64_t>> SqlStore<Connection>::CountRows() {
  return WithReader([](auto& c) -> absl::StatusOr<std::map<std::string, int64_t>> {
    GALLOP_ASSIGN_OR_RETURN(auto txn, BeginRead(c));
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

#endif  // GALLOP_STORAGE_SQL_STORE_IMPL_H_
