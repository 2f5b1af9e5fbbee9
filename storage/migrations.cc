// Schema history (version 2 adds strain_histograms; see its entry). Design notes for version 1:
// - AUTOINCREMENT on animations and models: ids and versions are never reused after a delete,
//   as the API promises.
// - Every child table references animations ON DELETE CASCADE, and each has an index that
//   starts with animation_id (its primary key, or label_sequences_by_animation), so a delete
//   is a handful of index range deletions.
// - Frames and footprints are BLOBs in rowid tables (large rows overflow badly in WITHOUT ROWID
//   tables); small many-row tables are WITHOUT ROWID.
// - models_single_active, a partial unique index, makes "at most one active model" a constraint
//   rather than a convention; activation clears the old flag before setting the new one.
#include "storage/migrations.h"

#include <utility>

#include "absl/strings/str_replace.h"

namespace gallop::storage {

const std::vector<Migration>& SchemaMigrations() {
  static const auto* const kMigrations = new std::vector<Migration>{
      {1, "initial schema", R"sql(
PRAGMA application_id = 1195461712;

CREATE TABLE animations (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  name TEXT NOT NULL CHECK (length(name) > 0),
  frame_rate REAL NOT NULL CHECK (frame_rate > 0),
  num_frames INTEGER NOT NULL CHECK (num_frames >= 1),
  num_vertices INTEGER NOT NULL CHECK (num_vertices >= 0),
  num_triangles INTEGER NOT NULL CHECK (num_triangles >= 0),
  num_key_frames INTEGER NOT NULL CHECK (num_key_frames >= 1),
  num_temporal_segments INTEGER NOT NULL CHECK (num_temporal_segments >= 1),
  num_spatiotemporal_segments INTEGER NOT NULL CHECK (num_spatiotemporal_segments >= 0),
  content_hash TEXT NOT NULL UNIQUE CHECK (length(content_hash) = 64),
  draco_bytes INTEGER NOT NULL CHECK (draco_bytes >= 0),
  created_at_us INTEGER NOT NULL
);

CREATE TABLE animation_tags (
  animation_id INTEGER NOT NULL REFERENCES animations(id) ON DELETE CASCADE,
  tag TEXT NOT NULL CHECK (length(tag) > 0),
  PRIMARY KEY (animation_id, tag)
) WITHOUT ROWID;
CREATE INDEX animation_tags_by_tag ON animation_tags(tag, animation_id);

CREATE TABLE frames (
  animation_id INTEGER NOT NULL REFERENCES animations(id) ON DELETE CASCADE,
  frame_index INTEGER NOT NULL CHECK (frame_index >= 0),
  draco BLOB NOT NULL,
  PRIMARY KEY (animation_id, frame_index)
);

CREATE TABLE analyses (
  animation_id INTEGER PRIMARY KEY REFERENCES animations(id) ON DELETE CASCADE,
  theta1 REAL NOT NULL,
  theta2 REAL NOT NULL,
  tau_s REAL NOT NULL,
  min_segment_voxels INTEGER NOT NULL CHECK (min_segment_voxels >= 0),
  temporal_threshold REAL NOT NULL,
  deformed_voxels INTEGER NOT NULL CHECK (deformed_voxels >= 0),
  num_components INTEGER NOT NULL CHECK (num_components >= 0),
  dropped_components INTEGER NOT NULL CHECK (dropped_components >= 0),
  dropped_voxels INTEGER NOT NULL CHECK (dropped_voxels >= 0),
  degenerate_voxels INTEGER NOT NULL CHECK (degenerate_voxels >= 0),
  degenerate_triangles INTEGER NOT NULL CHECK (degenerate_triangles >= 0),
  options_json TEXT NOT NULL CHECK (json_valid(options_json)),
  timings_json TEXT NOT NULL CHECK (json_valid(timings_json))
);

CREATE TABLE temporal_segments (
  animation_id INTEGER NOT NULL REFERENCES animations(id) ON DELETE CASCADE,
  segment_index INTEGER NOT NULL CHECK (segment_index >= 0),
  first_frame INTEGER NOT NULL CHECK (first_frame >= 0),
  last_frame INTEGER NOT NULL CHECK (last_frame >= first_frame),
  ds REAL NOT NULL,
  PRIMARY KEY (animation_id, segment_index)
) WITHOUT ROWID;

CREATE TABLE spatiotemporal_segments (
  animation_id INTEGER NOT NULL REFERENCES animations(id) ON DELETE CASCADE,
  segment_index INTEGER NOT NULL CHECK (segment_index >= 0),
  first_frame INTEGER NOT NULL CHECK (first_frame >= 0),
  last_frame INTEGER NOT NULL CHECK (last_frame >= first_frame),
  deformed_voxels INTEGER NOT NULL CHECK (deformed_voxels >= 0),
  triangle_count INTEGER NOT NULL CHECK (triangle_count >= 0),
  footprint BLOB NOT NULL,
  PRIMARY KEY (animation_id, segment_index)
);

CREATE TABLE key_frames (
  animation_id INTEGER NOT NULL REFERENCES animations(id) ON DELETE CASCADE,
  key_frame_index INTEGER NOT NULL CHECK (key_frame_index >= 0),
  first_frame INTEGER NOT NULL CHECK (first_frame >= 0),
  last_frame INTEGER NOT NULL CHECK (last_frame >= first_frame),
  num_nodes INTEGER NOT NULL CHECK (num_nodes >= 0),
  num_edges INTEGER NOT NULL CHECK (num_edges >= 0),
  graph BLOB NOT NULL,
  node_of_triangle BLOB NOT NULL,
  PRIMARY KEY (animation_id, key_frame_index)
);

CREATE TABLE models (
  version INTEGER PRIMARY KEY AUTOINCREMENT,
  blob BLOB NOT NULL,
  created_at_us INTEGER NOT NULL,
  trained_on_animations INTEGER NOT NULL CHECK (trained_on_animations >= 0),
  metadata_json TEXT NOT NULL CHECK (json_valid(metadata_json)),
  is_active INTEGER NOT NULL DEFAULT 0 CHECK (is_active IN (0, 1))
);
CREATE UNIQUE INDEX models_single_active ON models(is_active) WHERE is_active = 1;

CREATE TABLE label_sequences (
  model_version INTEGER NOT NULL REFERENCES models(version) ON DELETE CASCADE,
  animation_id INTEGER NOT NULL REFERENCES animations(id) ON DELETE CASCADE,
  labels BLOB NOT NULL,
  self_score REAL NOT NULL CHECK (self_score >= 0),
  PRIMARY KEY (model_version, animation_id)
) WITHOUT ROWID;
CREATE INDEX label_sequences_by_animation ON label_sequences(animation_id);
)sql"},
      // Version 2: per-frame strain histograms, the second descriptor of methods that weigh
      // them in (MethodOptions::histogram_weight). A table of its own rather than a column of
      // analyses: most methods store none, and the query index reads them in one ordered scan.
      {2, "strain histograms", R"sql(
CREATE TABLE strain_histograms (
  animation_id INTEGER PRIMARY KEY REFERENCES animations(id) ON DELETE CASCADE,
  bins INTEGER NOT NULL CHECK (bins BETWEEN 1 AND 256),
  histograms BLOB NOT NULL
);
)sql"},
      // Version 3: the change log (Store::ChangesSince) replicas on one database follow. One
      // row per committed write, appended in the write's transaction; seq orders them because
      // writes are serial (SQLite's one writer, PostgreSQL's advisory write lock).
      {3, "change log", R"sql(
CREATE TABLE changes (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  kind TEXT NOT NULL CHECK (kind IN ('insert', 'delete', 'analysis', 'metadata', 'model')),
  subject INTEGER NOT NULL
);
)sql"},
  };
  return *kMigrations;
}

namespace {

// `sql` of SchemaMigrations() in PostgreSQL's dialect. The schema is written once, in SQLite's
// words, and these rewrites are all its statements need.
std::string ToPostgresDialect(std::string sql) {
  const std::pair<const char*, const char*> kRewrites[] = {
      {"PRAGMA application_id = 1195461712;", ""},
      {"INTEGER PRIMARY KEY AUTOINCREMENT", "BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY"},
      {"is_active INTEGER", "is_active SMALLINT"},
      {"INTEGER", "BIGINT"},
      {"REAL", "DOUBLE PRECISION"},
      {"BLOB", "BYTEA"},
      {") WITHOUT ROWID;", ");"},
      {"CHECK (json_valid(options_json))", "CHECK (options_json::json IS NOT NULL)"},
      {"CHECK (json_valid(timings_json))", "CHECK (timings_json::json IS NOT NULL)"},
      {"CHECK (json_valid(metadata_json))", "CHECK (metadata_json::json IS NOT NULL)"},
  };
  for (const auto& [from, to] : kRewrites) sql = absl::StrReplaceAll(sql, {{from, to}});
  return sql;
}

}  // namespace

const std::vector<Migration>& PostgresSchemaMigrations() {
  static const auto* const kMigrations = [] {
    auto* steps = new std::vector<Migration>(SchemaMigrations());
    for (Migration& step : *steps) step.sql = ToPostgresDialect(step.sql);
    return steps;
  }();
  return *kMigrations;
}

}  // namespace gallop::storage
