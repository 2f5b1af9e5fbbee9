// The persistence interface the service uses: stored animations with their Draco frames,
// analyses, evolving graphs and spatio-temporal segments; versioned cluster models; and each
// model's label sequences. Plain C++ values only (core/ types, no protobuf, no SQLite), so tests
// run on SqliteStore(":memory:") and another database can stand behind the same interface.
//
// Every implementation is thread-safe: any method may be called from any thread at any time.
// Every mutating method is atomic (all or nothing) and durable once it returns OK.
// Common errors: INVALID_ARGUMENT (a record breaks a documented invariant; the message names
// the field), NOT_FOUND (unknown id or version), UNAVAILABLE (database busy or I/O error;
// retry), DATA_LOSS (a stored record failed to decode), INTERNAL (a bug).
#ifndef GALLOP_STORAGE_STORE_H_
#define GALLOP_STORAGE_STORE_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "absl/types/span.h"
#include "core/analysis/evolving_graph.h"
#include "core/analysis/spatiotemporal_segmentation.h"
#include "core/analysis/temporal_segmentation.h"

namespace gallop::storage {

// Wall time of one stage of the ingest ("decode", "strain", ...), in the order they ran.
struct StageTiming {
  std::string stage;
  double seconds = 0;
  bool operator==(const StageTiming&) const = default;
};

// What the analysis found, minus the evolving graph (stored and read separately).
struct AnalysisRecord {
  // boundaries (first frame of each segment), segment_ds, threshold and options (theta1,
  // theta2) are stored. The M x M `ds` matrix is not (it is quadratic in the frame count and
  // only used while segmenting): it reads back empty.
  TemporalSegmentation temporal;
  // segments (with footprints), counts and options (tau_s, min_segment_voxels).
  // num_frames and num_triangles are taken from the animation on insert and on read.
  SpatioTemporalSegmentation spatiotemporal;
  // From StrainField: voxels and distinct triangles that were degenerate.
  int64_t degenerate_voxels = 0;
  int degenerate_triangles = 0;
  // Every effective analysis option as a JSON object, stored verbatim (the service decides the
  // keys; storage only checks that it is valid JSON). Empty means "{}".
  std::string options_json;
  std::vector<StageTiming> timings;
  // Per-frame strain histograms (Analysis::histograms) when the method computes them: rows of
  // histogram_bins (in [1, 256]) shares in [0, 1] (up to 1e-9 of rounding) for the last 1 to
  // frames - 1 frames, row-major; empty (bins 0) otherwise.
  int histogram_bins = 0;
  std::vector<double> histograms;
};

// Labels of one animation under one model: one cluster label per key frame, in key-frame order,
// and the Smith-Waterman self-score delta_AA (>= 0) of that sequence.
struct AnimationLabels {
  int64_t animation_id = 0;
  std::vector<int32_t> labels;
  double self_score = 0;
  bool operator==(const AnimationLabels&) const = default;
};

// Everything one ingest writes. InsertAnimation validates it:
// - name non-empty; tags non-empty strings (duplicates are dropped, stored sorted);
// - frame_rate finite and > 0; at least one frame, each frame non-empty;
// - num_vertices >= 0, num_triangles >= 1;
// - temporal: boundaries start at 0, strictly ascending, < frames; one segment_ds per boundary;
// - spatio-temporal segments: 0 <= first_frame <= last_frame < frames, footprint strictly
//   ascending in [0, num_triangles), deformed_voxels >= 0;
// - evolving graph: at least one key frame; key frames partition [0, frames) in order (the
//   first starts at 0, each starts one after the previous ends, the last ends at frames - 1);
//   each graph has kinds and sizes of equal length, sizes >= 0, edges u < v in range, sorted,
//   unique; active_segments ascending, indices into the segments; node_of_triangle empty or
//   num_triangles entries in [0, num_nodes);
// - labels, when given: model_version names a stored model, one label >= 0 per key frame,
//   self_score finite and >= 0 (its animation_id is ignored: the new id is used).
struct NewAnimation {
  std::string name;
  std::vector<std::string> tags;
  // Frames per second.
  double frame_rate = 0;
  int num_vertices = 0;
  int num_triangles = 0;
  // The Draco bitstreams as uploaded, in frame order; their count is the frame count.
  std::vector<std::string> frames;
  // ContentHash(frames) when the caller already computed it (the service hashes frames as they
  // stream in, to look for a duplicate before analysing); empty: InsertAnimation computes it.
  // Must be 64 lowercase hex digits and is trusted to match the frames.
  std::string content_hash;
  AnalysisRecord analysis;
  EvolvingGraph evolving_graph;
  // Labels under an existing model, written in the same transaction so the animation is never
  // visible without them. 0 / empty when no model exists yet.
  int64_t model_version = 0;
  std::optional<AnimationLabels> labels;
  // Asked inside the write transaction, right before it commits: true rolls everything back and
  // InsertAnimation returns CANCELLED (the upload's client left while it was being written).
  // Empty: never abandoned.
  std::function<bool()> abandoned;
};

// What decides whether a stored analysis must be redone: the options it was made with.
struct StoredAnalysisOptions {
  int64_t animation_id = 0;
  double frame_rate = 0;
  // AnalysisRecord::options_json as stored ("{}" when it was inserted empty).
  std::string options_json;
  bool operator==(const StoredAnalysisOptions&) const = default;
};

// Metadata of a stored animation (no frames, no analysis arrays).
struct AnimationRecord {
  int64_t id = 0;
  std::string name;
  // Sorted, unique.
  std::vector<std::string> tags;
  double frame_rate = 0;
  int num_frames = 0;
  int num_vertices = 0;
  int num_triangles = 0;
  int num_key_frames = 0;
  int num_temporal_segments = 0;
  int num_spatiotemporal_segments = 0;
  // ContentHash() of the frames (storage/content_hash.h): 64 lowercase hex digits.
  std::string content_hash;
  // Sum of the frame sizes, bytes.
  int64_t draco_bytes = 0;
  // When the insert committed, microsecond precision.
  absl::Time created_at;
  bool operator==(const AnimationRecord&) const = default;
};

struct InsertedAnimation {
  int64_t id = 0;
  // True when an animation with the same content hash was already stored: `id` is that one and
  // nothing was written (the new record's name, tags and analysis are discarded).
  bool already_existed = false;
};

// What UpdateAnimation changes; a field left nullopt keeps its stored value. The name, when
// set, must be non-empty; the tags, when set, replace the stored ones (empty removes them all;
// each non-empty, duplicates dropped, stored sorted).
struct AnimationUpdate {
  std::optional<std::string> name;
  std::optional<std::vector<std::string>> tags;
};

struct ListRequest {
  // Rows wanted, in [1, 10000].
  int page_size = 100;
  // Only ids > after_id; 0 for the first page.
  int64_t after_id = 0;
  // Only animations holding every one of these tags (duplicates ignored).
  std::vector<std::string> required_tags;
};

struct AnimationPage {
  // Ascending id.
  std::vector<AnimationRecord> animations;
  // Pass as after_id for the next page; 0 when this page is the last.
  int64_t next_after_id = 0;
};

// How much of the evolving graph a read decodes.
enum class Detail {
  kSummary,  // KeyFrame::node_of_triangle is left empty (it holds one entry per triangle)
  kFull,
};

struct NewModel {
  // The serialised model, opaque to storage (it carries its own format version).
  std::string blob;
  // Stored animations the model was trained on, >= 0.
  int64_t trained_on_animations = 0;
  // Parameters and statistics for display (K, prototypes, PCA components, ...) as a JSON
  // object; empty means "{}".
  std::string metadata_json;
  // Versions kept once this one is stored: the keep_versions newest (this one included) and
  // the active one; every older version is deleted with its label sequences in the same
  // transaction. 0 keeps every version, otherwise >= 1. Default 0.
  int keep_versions = 0;
};

struct ModelRecord {
  // Positive and increasing; never reused.
  int64_t version = 0;
  std::string blob;
  absl::Time created_at;
  int64_t trained_on_animations = 0;
  std::string metadata_json;
  bool is_active = false;
  bool operator==(const ModelRecord&) const = default;
};

struct InsertedModel {
  int64_t version = 0;
  // Label sequences written. Sequences of animations deleted since the caller read them are
  // skipped (training runs for a while; a delete in between must not fail it).
  int64_t labelled_animations = 0;
  // Older versions deleted to honour NewModel::keep_versions.
  int64_t pruned_versions = 0;
};

// One animation as the in-memory query index needs it: everything to filter, rank and map an
// alignment back to frames without reading the database per query.
struct IndexedAnimation {
  int64_t animation_id = 0;
  std::string name;
  std::vector<std::string> tags;
  int num_frames = 0;
  // First frame of each key frame, ascending, [0] == 0; key frame k covers
  // [key_frame_starts[k], key_frame_starts[k + 1] - 1], the last one ends at num_frames - 1.
  std::vector<int32_t> key_frame_starts;
  // One label per key frame.
  std::vector<int32_t> labels;
  double self_score = 0;
  // The analysis' strain histograms (AnalysisRecord::histograms), empty when none were stored.
  int histogram_bins = 0;
  std::vector<double> histograms;
  // The animation's frame rate (frames per second), which times the frame codes.
  double frame_rate = 0;
  bool operator==(const IndexedAnimation&) const = default;
};

// What one committed write changed, in the change log every write appends to in its own
// transaction (so a change is visible exactly when its effect is). Sequence numbers are
// positive, increase in commit order (writes are serial on every backend) and are never
// reused; replicas sharing a database follow the log to keep their in-memory state current.
enum class ChangeKind {
  kInsert,    // animation `subject` was stored
  kDelete,    // animation `subject` was deleted
  kAnalysis,  // animation `subject` was re-analysed (its label sequences were dropped)
  kMetadata,  // animation `subject` got another name or other tags (UpdateAnimation)
  kModel,     // model version `subject` became the active one
};

struct Change {
  int64_t seq = 0;
  ChangeKind kind = ChangeKind::kInsert;
  int64_t subject = 0;
  bool operator==(const Change&) const = default;
};

// Held while this process trains a model; released on destruction (or when the process dies).
class TrainingLock {
 public:
  virtual ~TrainingLock() = default;
};

class Store {
 public:
  virtual ~Store() = default;

  // Writes the animation, its frames, tags, analysis, temporal and spatio-temporal segments,
  // key frames and (optionally) labels in one transaction: on any error nothing is left behind.
  // Idempotent by content: when ContentHash(animation.frames) is already stored, returns that
  // id with already_existed = true and writes nothing. Errors: INVALID_ARGUMENT (see
  // NewAnimation; also a model_version that does not exist).
  virtual absl::StatusOr<InsertedAnimation> InsertAnimation(const NewAnimation& animation) = 0;

  // The id stored under `content_hash`, or nullopt. Lets the service skip the analysis of a
  // repeated upload.
  virtual absl::StatusOr<std::optional<int64_t>> FindByContentHash(
      const std::string& content_hash) = 0;

  // NOT_FOUND for an unknown id.
  virtual absl::StatusOr<AnimationRecord> GetAnimation(int64_t id) = 0;

  // One page in ascending id order. INVALID_ARGUMENT for page_size outside [1, 10000] or
  // after_id < 0.
  virtual absl::StatusOr<AnimationPage> ListAnimations(const ListRequest& request) = 0;

  // Removes the animation and everything that refers to it (frames, tags, analysis, segments,
  // key frames, label sequences of every model). NOT_FOUND for an unknown id.
  virtual absl::Status DeleteAnimation(int64_t id) = 0;

  // Applies `update` to animation `id` in one transaction and returns the record as it is then.
  // NOT_FOUND for an unknown id, INVALID_ARGUMENT for an empty name or tag.
  virtual absl::StatusOr<AnimationRecord> UpdateAnimation(int64_t id,
                                                          const AnimationUpdate& update) = 0;

  virtual absl::StatusOr<int64_t> CountAnimations() = 0;

  // Replaces the analysis, spatio-temporal segments and evolving graph of animation `id` (when
  // the analysis method changed) and drops its label sequences under every model, since they
  // label the old key frames, in one transaction. Validated as for InsertAnimation against the
  // stored frame and triangle counts. NOT_FOUND for an unknown id, INVALID_ARGUMENT.
  virtual absl::Status ReplaceAnalysis(int64_t id, const AnalysisRecord& analysis,
                                       const EvolvingGraph& evolving_graph) = 0;
  // The analysis options of every stored animation, ascending id, from one snapshot and one
  // query (no segment or graph is decoded), for the method check at start-up.
  virtual absl::StatusOr<std::vector<StoredAnalysisOptions>> ListAnalysisOptions() = 0;

  // The stored Draco frames, byte for byte as uploaded, in frame order. NOT_FOUND for an
  // unknown id.
  virtual absl::StatusOr<std::vector<std::string>> GetFrames(int64_t id) = 0;
  // One frame, for streaming without holding every frame; NOT_FOUND for an unknown id or a
  // frame index outside [0, frames).
  virtual absl::StatusOr<std::string> GetFrame(int64_t id, int frame_index) = 0;

  // The analysis as inserted (see AnalysisRecord for what is not kept). NOT_FOUND.
  virtual absl::StatusOr<AnalysisRecord> GetAnalysis(int64_t id) = 0;
  // The evolving graph as inserted. NOT_FOUND.
  virtual absl::StatusOr<EvolvingGraph> GetEvolvingGraph(int64_t id, Detail detail) = 0;

  // Stores a new model version with the label sequences of the animations it relabelled and,
  // when `activate`, makes it the active one, all in one transaction: readers see either the
  // old active version with its labels or the new one with its labels, never a mix. Each
  // sequence must hold one label >= 0 per key frame of its animation and a finite self_score
  // >= 0 (INVALID_ARGUMENT otherwise, and nothing is written). Versions beyond
  // model.keep_versions are pruned in the same transaction, so a crash leaves either the old
  // set of versions or the new, pruned one.
  virtual absl::StatusOr<InsertedModel> InsertModel(const NewModel& model,
                                                    absl::Span<const AnimationLabels> labels,
                                                    bool activate) = 0;
  // Makes `version` the only active model (atomically). NOT_FOUND for an unknown version.
  virtual absl::Status ActivateModel(int64_t version) = 0;
  // NOT_FOUND when no model is active (none trained yet).
  virtual absl::StatusOr<ModelRecord> GetActiveModel() = 0;
  // NOT_FOUND for an unknown version.
  virtual absl::StatusOr<ModelRecord> GetModel(int64_t version) = 0;

  // Inserts or replaces label sequences under `version` in one transaction (used to label
  // animations ingested while a model was being trained). Validation and the skipping of
  // deleted animations as for InsertModel; returns the number written. NOT_FOUND for an unknown
  // version.
  virtual absl::StatusOr<int64_t> PutLabelSequences(int64_t version,
                                                    absl::Span<const AnimationLabels> labels) = 0;
  // Every animation labelled under `version`, ascending id, from one consistent snapshot.
  // NOT_FOUND for an unknown version.
  virtual absl::StatusOr<std::vector<IndexedAnimation>> LoadLabelSequences(int64_t version) = 0;
  // Ids of the stored animations without a label sequence under `version`, ascending.
  // NOT_FOUND for an unknown version.
  virtual absl::StatusOr<std::vector<int64_t>> ListUnlabelled(int64_t version) = 0;

  // The changes committed after `after_seq` (>= 0), ascending seq, at most `limit` (in [1,
  // 10000]). INVALID_ARGUMENT for arguments out of range.
  virtual absl::StatusOr<std::vector<Change>> ChangesSince(int64_t after_seq, int limit) = 0;
  // The seq of the newest committed change, 0 when none.
  virtual absl::StatusOr<int64_t> LatestChange() = 0;
  // The index entry of animation `id` under `version` (as LoadLabelSequences gives it), or
  // nullopt when the animation is gone or has no label sequence under that version. NOT_FOUND
  // for an unknown version.
  virtual absl::StatusOr<std::optional<IndexedAnimation>> LoadLabelSequence(int64_t version,
                                                                            int64_t id) = 0;
  // The right to train: a lock no other holder, in this process or (on PostgreSQL) any other
  // process on the database, holds at the same time. ABORTED "a training is in progress on
  // another replica" when it is taken; never waits.
  virtual absl::StatusOr<std::unique_ptr<TrainingLock>> TryLockTraining() = 0;

  // Rows per table, by table name, for tests and diagnostics (e.g. "nothing changed").
  virtual absl::StatusOr<std::map<std::string, int64_t>> CountRows() = 0;

  // Finishes pending work (e.g. a checkpoint) and closes every connection; the status says
  // whether that went cleanly, and nothing committed is lost either way. Idempotent. No other
  // method may be called after it.
  virtual absl::Status Close() = 0;
};

}  // namespace gallop::storage

#endif  // GALLOP_STORAGE_STORE_H_
