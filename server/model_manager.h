// The model lifecycle of the service: which cluster model is active, the label index that goes
// with it, labelling of new animations, and training (docs/method.md#cluster-model). Training
// builds a new version from the whole stored corpus, relabels every animation and switches in one
// step:
// - the model and every label sequence are written in one transaction while the model is still
//   inactive, then ActivateModel() makes it current in another, and the in-memory state (model +
//   index) is swapped under the same exclusive lock, so readers see the old version with its
//   labels or the new one with its labels, never a mix;
// - animations ingested while training ran were labelled with the old version (or not at all);
//   they are labelled with the new one before the switch (ListUnlabelled), first without the
//   lock and then, for the few that arrived meanwhile, under it;
// - one training at a time; the first model is trained on its own as soon as the corpus holds
//   min_train_animations, and a new one once the corpus has grown by retrain_factor since the
//   active model was trained, both on a background thread.
// Readers take a std::shared_ptr<const ServingState> snapshot and never wait for training.
//
// Replicas on one database (docs/design.md#replicas): CatchUp() applies what other processes
// committed, read from the store's change log after the last change applied (ingests and deletes
// to the index; a new active version is loaded and swapped in as after a local training), and a
// training holds the store's training lock, so one replica trains at a time.
#ifndef GALLOP_SERVER_MODEL_MANAGER_H_
#define GALLOP_SERVER_MODEL_MANAGER_H_

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "core/analysis/evolving_graph.h"
#include "core/similarity/graph_edit_distance.h"
#include "core/similarity/motion_model.h"
#include "server/label_index.h"
#include "storage/store.h"

namespace gallop::server {

// Parameters of one training (TrainModelRequest after defaults).
struct TrainParams {
  // Clusters K, in [2, 64]. gallopd sets the default from its method (MethodOptions).
  int num_clusters = 8;
  // Fraction of the embedding variance the PCA keeps, in (0, 1]. Default 0.95.
  double pca_variance = 0.95;
  // Cap on the prototype graphs, in [1, 4096]. Default 256.
  int max_prototypes = 256;
  // Seed of k-means++ and the prototype selection. Default 1234.
  uint64_t seed = 1234;
};

// INVALID_ARGUMENT naming the field when a parameter is outside its range.
absl::Status ValidateTrainParams(const TrainParams& params);

// What GetModel reports about a version, read from its blob and metadata.
struct ModelInfo {
  int64_t version = 0;
  absl::Time trained_at;
  // Stored animations when the training started.
  int64_t trained_on_animations = 0;
  // Distinct (up to isomorphism) key-frame graphs of that corpus.
  int64_t trained_on_graphs = 0;
  int num_clusters = 0;
  // Distinct training graphs per cluster, num_clusters entries.
  std::vector<int64_t> cluster_graphs;
  int num_prototypes = 0;
  int pca_components = 0;
  // Fraction of the embedding variance the kept components explain.
  double explained_variance = 0;
  double gap_cost = 0;
  // As requested (the model may clamp num_clusters).
  TrainParams params;
};

// The model the service answers with and its index, as one immutable snapshot. version == 0
// (model == nullptr) before the first model exists.
struct ServingState {
  int64_t version = 0;
  std::shared_ptr<const MotionModel> model;
  // Edit distances of this model's GED options, shared by every labelling call (thread-safe);
  // it only memoises, so it never changes a label.
  std::shared_ptr<GedCache> cache;
  // Never null; empty when version == 0.
  std::shared_ptr<const LabelIndex> index;
  ModelInfo info;
};

enum class TrainStage {
  kLoading,
  kPrototypes,
  kEmbedding,
  kPca,
  kClustering,
  kLabelling,
  kStoring,
  kDone,
};

struct TrainProgress {
  TrainStage stage = TrainStage::kLoading;
  // Overall progress in [0, 1], non-decreasing over one training.
  double fraction = 0;
  std::string message;
};

// Called on the training thread after each step; may be empty.
using ProgressSink = std::function<void(const TrainProgress&)>;
// Polled between steps; true abandons the training (CANCELLED) unless the switch has begun.
using CancelCheck = std::function<bool()>;

struct ModelManagerOptions {
  // Smallest corpus a model is trained on, >= 2. Default 2.
  int min_train_animations = 2;
  // Retrain automatically once the corpus holds retrain_factor times the animations the active
  // model was trained on; 0 disables automatic retraining, otherwise > 1. Default 2.
  double retrain_factor = 2;
  // Train the first model automatically once min_train_animations are stored. Default true.
  bool auto_train = true;
  // Parameters of automatic trainings before any model exists; later ones reuse the active
  // model's parameters.
  TrainParams default_params;
  // Every other option of a training (edit distance, k-means restarts, gap factor, ...): the
  // server's method preset (core/method.h). TrainParams override its four fields.
  MotionModelOptions model_base;
  // Name of that preset, recorded in each model's metadata.
  std::string method_name = "default";
  // The active model was trained on analyses that have been redone since (ReanalyseStale, after
  // a change of method): train a new one at once, in the background, with the active model's
  // parameters; queries are answered from the old one until the switch.
  bool retrain_at_start = false;
  // Labelling stops using the shared GED cache once it holds this many distance pairs (each
  // costs about two canonical forms of memory), so the cache cannot grow without bound.
  int64_t max_cache_pairs = int64_t{1} << 21;
  // Model versions kept in the store, >= 1: each training deletes all but the newest
  // keep_models and the active one, with their label sequences, in the transaction that stores
  // the new version. Default 3.
  int keep_models = 3;
};

// Labels of one animation under a model and their Smith-Waterman self-score.
struct SequenceLabels {
  std::vector<int32_t> labels;
  double self_score = 0;
};

// Labels every key frame of `key_frames` with `model` (nearest centre) and scores the sequence
// against itself. `cache` may be null. Thread-safe.
SequenceLabels LabelKeyFrames(const MotionModel& model, GedCache* cache,
                              absl::Span<const KeyFrame> key_frames);

// The index entry of a new animation.
storage::IndexedAnimation IndexEntryFor(int64_t id, const storage::NewAnimation& animation,
                                        const SequenceLabels& labels);

struct CommitResult {
  storage::InsertedAnimation inserted;
  // Version the animation was labelled with; 0 when none existed.
  int64_t model_version = 0;
  double labelling_seconds = 0;
  double store_seconds = 0;
};

class ModelManager {
 public:
  // Loads the active model (if any) and its label index from `store`, labels stored animations
  // that lack labels under it (left by an interrupted switch), and starts the background
  // trainer, which trains at once when the corpus already calls for it. `store` must outlive
  // the manager. Errors: the store's, DATA_LOSS when the active model's blob does not decode,
  // INVALID_ARGUMENT for options out of range.
  static absl::StatusOr<std::unique_ptr<ModelManager>> Create(storage::Store* store,
                                                              const ModelManagerOptions& options);
  // Stop()s.
  ~ModelManager();
  ModelManager(const ModelManager&) = delete;
  ModelManager& operator=(const ModelManager&) = delete;

  // The current snapshot; never null. Thread-safe, lock held only to copy the pointer.
  std::shared_ptr<const ServingState> state() const;

  // The current snapshot once it has a model. Before the first model: waits while a training is
  // running or due (a fresh server answers its first queries without a manual step), until
  // `deadline` (DEADLINE_EXCEEDED) or `cancelled()` (CANCELLED); returns FAILED_PRECONDITION
  // saying what is missing when no training can produce one ("need at least 2 stored
  // animations to train the cluster model, have 1").
  absl::StatusOr<std::shared_ptr<const ServingState>> AwaitModel(absl::Time deadline,
                                                                 const CancelCheck& cancelled);

  // Labels `animation` with the active model (if any), inserts it with its labels in one
  // transaction, and adds it to the index, all under the shared side of the switch lock so a
  // model switch cannot slip in between. An animation already stored (by content) changes
  // nothing. May request an automatic training. Errors: the store's.
  absl::StatusOr<CommitResult> CommitAnimation(storage::NewAnimation animation);

  // Deletes from the store, then from the index. NOT_FOUND for an unknown id.
  absl::Status DeleteAnimation(int64_t id);

  // Applies `update` in the store, then to the index (so queries filter and report by the new
  // name and tags as soon as it returns), and returns the stored record. Errors: the store's.
  absl::StatusOr<storage::AnimationRecord> UpdateAnimation(int64_t id,
                                                           const storage::AnimationUpdate& update);
  // Applies every change committed to the store since the last one applied (at first: since
  // Create read the store), by this process or another: a stored animation is added to the
  // index with its labels under the active version (labelled here and written when the writer
  // used an older version), a deleted one removed, a newly active version loaded (its
  // stragglers labelled) and swapped in under the exclusive side of the switch lock. Applying a
  // change twice is harmless. One call at a time (others wait). Errors: the store's; the changes
  // after the failed one stay for the next call.
  absl::Status CatchUp();
  // The seq of the last change CatchUp applied (or Create's starting point).
  int64_t applied_change() const;

  // Trains a new version on the stored corpus and switches to it (see the file comment), on the
  // calling thread. Errors: ABORTED while another training runs (in this process, or in another
  // replica: the store's training lock), FAILED_PRECONDITION when the
  // corpus holds fewer than min_train_animations, INVALID_ARGUMENT for params, CANCELLED, and
  // the store's.
  absl::StatusOr<ModelInfo> Train(const TrainParams& params, const ProgressSink& progress,
                                  const CancelCheck& cancelled);

  // The snapshot's shared GED cache while it holds fewer than max_cache_pairs distances, else
  // null (labelling then dedupes within each call only), for labelling outside the manager.
  GedCache* LabellingCache(const ServingState& state) const;

  // The parameters of a training that sets none: the server method's (Options::default_params).
  const TrainParams& default_params() const { return options_.default_params; }
  // Stored animations, as counted by the manager (ingests and deletes keep it current).
  int64_t corpus_size() const { return corpus_.load(); }
  // True while a training runs (for tests and logs).
  bool training() const;
  // Blocks until no training runs and none is due, or `deadline`; true when idle. For tests.
  bool WaitUntilIdle(absl::Time deadline);

  // Stops the background trainer: a training in progress is abandoned at its next step (an
  // edit-distance pass already started runs to its end), then the thread is joined. Idempotent.
  void Stop();

 private:
  ModelManager(storage::Store* store, const ModelManagerOptions& options);
  absl::Status Load();
  // The serving state of the store's active model (labelling its stragglers first), or the
  // empty state when none is active.
  absl::StatusOr<std::shared_ptr<ServingState>> LoadActiveState();
  absl::Status ApplyChange(const storage::Change& change);
  // Adds stored animation `id` to the index (replacing its entry when `reanalysed`), or drops it
  // when it is gone.
  absl::Status ApplyStoredAnimation(int64_t id, bool reanalysed);
  // Swaps in the store's active model when it is not the one served.
  absl::Status ReloadActiveModel();
  // Publishes the index without `id` when it holds it; the caller holds switch_mu_ (shared).
  void RemoveFromIndex(int64_t id);
  // Publishes the index with `record`'s name and tags for its animation when it holds it; the
  // caller holds switch_mu_ (shared).
  void PublishMetadata(const storage::AnimationRecord& record);
  // A name or tag change another replica committed: the stored record's, published.
  absl::Status ApplyMetadata(int64_t id);
  // The store's training lock, then CatchUp (logged when it fails), so a training starts from
  // what other replicas committed.
  absl::StatusOr<std::unique_ptr<storage::TrainingLock>> LockTraining();
  void BackgroundLoop();
  // The background loop's answer to a refused training lock (in the .cc file).
  void NoteLockRefused(int64_t corpus, const absl::Status& refused) ABSL_LOCKS_EXCLUDED(mu_);
  // Requests an automatic training when the corpus calls for one.
  void MaybeRequestTraining();
  bool TrainingDueLocked() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status NoModelErrorLocked() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // The training itself; the caller has set training_.
  absl::StatusOr<ModelInfo> RunTraining(const TrainParams& params, const ProgressSink& progress,
                                        const CancelCheck& cancelled);
  // RunTraining's storing step: writes `trained` and the training `labels` as a new inactive
  // version (pruning old ones to keep_models) and returns what the store reports.
  absl::StatusOr<storage::InsertedModel> InsertInactiveModel(
      const MotionModel& trained, const std::vector<storage::AnimationLabels>& labels,
      const ModelInfo& info);
  // RunTraining's switch to the stored version info->version: labels the animations ingested
  // since, then, holding switch_mu_ exclusively, the last of them, builds the label index,
  // activates the version and publishes the new serving state; sets info->trained_at. CANCELLED
  // only before the activation.
  absl::Status SwitchToModel(std::shared_ptr<const MotionModel> model,
                             std::shared_ptr<GedCache> cache, const CancelCheck& cancelled,
                             ModelInfo* info);
  // `trained`: the training succeeded (a new model is active).
  void EndTraining(bool trained);

  // Labels every animation stored without labels under `version` with `model` and writes them.
  absl::Status LabelStragglers(int64_t version, const MotionModel& model, GedCache* cache);
  void PublishLocked(std::shared_ptr<const ServingState> state) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  storage::Store* const store_;
  const ModelManagerOptions options_;
  std::atomic<int64_t> corpus_{0};

  // Shared by every commit and delete (label + insert + index update); exclusive for the
  // switch of a new model, so no animation is labelled with a version that is being replaced.
  absl::Mutex switch_mu_;
  // Serialises the copy-on-write index updates of concurrent commits and deletes (each builds
  // the next index from the current one); readers never take it.
  absl::Mutex index_mu_;

  // Held by CatchUp; the change-log position it has applied.
  mutable absl::Mutex follow_mu_;
  int64_t applied_seq_ ABSL_GUARDED_BY(follow_mu_) = 0;

  mutable absl::Mutex mu_;
  std::shared_ptr<const ServingState> state_ ABSL_GUARDED_BY(mu_);
  bool training_ ABSL_GUARDED_BY(mu_) = false;
  bool requested_ ABSL_GUARDED_BY(mu_) = false;
  // The active model no longer matches the stored analyses (retrain_at_start) until a training
  // succeeds.
  bool stale_model_ ABSL_GUARDED_BY(mu_) = false;
  bool stop_ ABSL_GUARDED_BY(mu_) = false;
  // Signalled when state_, training_ or stop_ change.
  absl::CondVar changed_;
  // Corpus size at the last failed automatic training, and its error; no automatic retry until
  // the corpus changes.
  std::optional<int64_t> failed_at_corpus_ ABSL_GUARDED_BY(mu_);
  absl::Status last_auto_error_ ABSL_GUARDED_BY(mu_);
  std::atomic<bool> stopping_{false};
  std::thread background_;
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_MODEL_MANAGER_H_
