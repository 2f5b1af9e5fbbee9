#include "server/model_manager.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/similarity/alignment.h"
#include "core/status_macros.h"
#include "core/status_util.h"
#include "nlohmann/json.hpp"
#include "spdlog/spdlog.h"

namespace gallop::server {
namespace {

constexpr int kListPageSize = 10000;
// Label sequences written per PutLabelSequences call while catching up.
constexpr size_t kStragglerBatch = 1000;
// Change-log entries read per ChangesSince call while catching up.
constexpr int kChangeBatch = 1000;
// How often a replica retries the training lock another replica holds (NoteLockRefused).
constexpr absl::Duration kLockRetryInterval = absl::Seconds(1);

double SecondsSince(absl::Time start) { return absl::ToDoubleSeconds(absl::Now() - start); }

absl::Status NeedAnimations(int min, int64_t have) {
  return WithReasonMetadata(
      WithReasonMetadata(
          WithReason(absl::FailedPreconditionError(absl::StrCat(
                         "need at least ", min,
                         " stored animations to train the cluster model, have ", have)),
                     "MODEL_NOT_TRAINED"),
          "needed_animations", absl::StrCat(min)),
      "stored_animations", absl::StrCat(have));
}

MotionModelOptions ModelOptionsFor(const MotionModelOptions& base, const TrainParams& params) {
  MotionModelOptions options = base;
  options.num_clusters = params.num_clusters;
  options.pca_variance = params.pca_variance;
  options.max_prototypes = params.max_prototypes;
  options.seed = params.seed;
  return options;
}

// Metadata stored beside the blob: what was asked for and what GetModel shows that the blob's
// TrainingStats do not hold (distinct graphs per cluster).
std::string MetadataJson(const ModelInfo& info, const std::string& method) {
  nlohmann::json j;
  j["method"] = method;
  j["num_clusters_requested"] = info.params.num_clusters;
  j["pca_variance_requested"] = info.params.pca_variance;
  j["max_prototypes"] = info.params.max_prototypes;
  j["seed"] = info.params.seed;
  j["trained_on_graphs"] = info.trained_on_graphs;
  j["cluster_graphs"] = info.cluster_graphs;
  j["num_prototypes"] = info.num_prototypes;
  j["pca_components"] = info.pca_components;
  j["explained_variance"] = info.explained_variance;
  j["gap_cost"] = info.gap_cost;
  return j.dump();
}

// Fields from the model itself; metadata refines them when present and well-formed.
ModelInfo InfoFrom(const storage::ModelRecord& record, const MotionModel& model) {
  ModelInfo info;
  info.version = record.version;
  info.trained_at = record.created_at;
  info.trained_on_animations = record.trained_on_animations;
  const TrainingStats& stats = model.stats();
  info.trained_on_graphs = stats.num_distinct_graphs;
  info.num_clusters = model.num_clusters();
  info.cluster_graphs.assign(stats.cluster_sizes.begin(), stats.cluster_sizes.end());
  info.num_prototypes = static_cast<int>(model.prototypes().size());
  info.pca_components = stats.pca_components;
  info.explained_variance = stats.explained_variance;
  info.gap_cost = model.scoring().gap;
  info.params.num_clusters = stats.num_clusters_requested;
  info.params.pca_variance = model.options().pca_variance;
  info.params.max_prototypes = model.options().max_prototypes;
  info.params.seed = model.options().seed;
  const nlohmann::json j =
      nlohmann::json::parse(record.metadata_json, nullptr, /*allow_exceptions=*/false);
  if (j.is_object()) {
    if (j.contains("trained_on_graphs") && j["trained_on_graphs"].is_number_integer()) {
      info.trained_on_graphs = j["trained_on_graphs"].get<int64_t>();
    }
    if (j.contains("cluster_graphs") && j["cluster_graphs"].is_array() &&
        j["cluster_graphs"].size() == static_cast<size_t>(info.num_clusters)) {
      info.cluster_graphs.clear();
      for (const auto& v : j["cluster_graphs"]) {
        info.cluster_graphs.push_back(v.is_number_integer() ? v.get<int64_t>() : 0);
      }
    }
    if (j.contains("num_clusters_requested") && j["num_clusters_requested"].is_number_integer()) {
      info.params.num_clusters = j["num_clusters_requested"].get<int>();
    }
  }
  return info;
}

// Sends one message to `progress` when there is a sink.
void ReportProgress(const ProgressSink& progress, TrainStage stage, double fraction,
                    std::string message) {
  if (progress) progress(TrainProgress{stage, fraction, std::move(message)});
}

// CANCELLED once `cancelled` (may be empty) says so, else OK.
absl::Status CheckNotCancelled(const CancelCheck& cancelled) {
  if (cancelled && cancelled()) {
    return absl::CancelledError("training cancelled; the active model is kept");
  }
  return absl::OkStatus();
}

// Every stored animation's id, ascending, read page by page.
absl::StatusOr<std::vector<int64_t>> ListAnimationIds(storage::Store& store) {
  std::vector<int64_t> ids;
  storage::ListRequest list;
  list.page_size = kListPageSize;
  while (true) {
    GALLOP_ASSIGN_OR_RETURN(storage::AnimationPage page, store.ListAnimations(list));
    for (const storage::AnimationRecord& a : page.animations) ids.push_back(a.id);
    if (page.next_after_id == 0) break;
    list.after_id = page.next_after_id;
  }
  return ids;
}

// The key-frame graphs a model is trained on, all animations' concatenated, and where each
// animation's run of them lies.
struct TrainingCorpus {
  struct Sequence {
    int64_t id;
    size_t begin;
    size_t count;
  };
  std::vector<Sequence> sequences;
  std::vector<Graph> graphs;
  // Per sequence, its stored strain histograms (frames x bins), when the frame codebook is
  // trained; empty otherwise.
  std::vector<Eigen::MatrixXd> histograms;
};

// Reads the evolving graph of each of `ids`, skipping animations deleted since they were
// listed. Reports progress up to 0.1 about twenty times and checks for cancellation as often.
// With `histograms`, each animation's stored strain histograms too (for the frame codebook).
absl::StatusOr<TrainingCorpus> LoadTrainingCorpus(storage::Store& store,
                                                  const std::vector<int64_t>& ids, bool histograms,
                                                  const ProgressSink& progress,
                                                  const CancelCheck& cancelled) {
  TrainingCorpus corpus;
  const size_t step = std::max<size_t>(1, ids.size() / 20);
  for (size_t i = 0; i < ids.size(); ++i) {
    absl::StatusOr<EvolvingGraph> graph = store.GetEvolvingGraph(ids[i], storage::Detail::kSummary);
    if (absl::IsNotFound(graph.status())) continue;
    GALLOP_RETURN_IF_ERROR(graph.status());
    if (histograms) {
      absl::StatusOr<storage::AnalysisRecord> analysis = store.GetAnalysis(ids[i]);
      if (absl::IsNotFound(analysis.status())) continue;
      GALLOP_RETURN_IF_ERROR(analysis.status());
      const int bins = analysis->histogram_bins;
      const size_t size = analysis->histograms.size();
      if (bins < 1 || size % static_cast<size_t>(bins) != 0) {
        return absl::FailedPreconditionError(absl::StrCat(
            "animation ", ids[i], " has ", size, " stored histogram values in rows of ", bins,
            " bins; the frame codebook needs its histograms"));
      }
      corpus.histograms.push_back(
          Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
              analysis->histograms.data(), static_cast<Eigen::Index>(size / bins), bins));
    }
    corpus.sequences.push_back({ids[i], corpus.graphs.size(), graph->key_frames.size()});
    for (KeyFrame& k : graph->key_frames) corpus.graphs.push_back(std::move(k.graph));
    if ((i + 1) % step == 0 || i + 1 == ids.size()) {
      GALLOP_RETURN_IF_ERROR(CheckNotCancelled(cancelled));
      ReportProgress(progress, TrainStage::kLoading, 0.1 * static_cast<double>(i + 1) / ids.size(),
                     absl::StrCat("read ", i + 1, "/", ids.size(), " evolving graphs"));
    }
  }
  return corpus;
}

// The graphs up to isomorphism, as the model counts them: each graph's canonical form and the
// first graph of each form.
struct GraphForms {
  std::vector<std::string> forms;
  absl::flat_hash_map<std::string, size_t> first_of_form;
};

// The forms of `graphs` (node kinds part of a form iff `node_kind_cost`), in parallel.
GraphForms DistinctGraphs(const std::vector<Graph>& graphs, bool node_kind_cost) {
  GraphForms out;
  out.forms.resize(graphs.size());
#pragma omp parallel for schedule(dynamic, 64)
  for (size_t g = 0; g < graphs.size(); ++g) {
    out.forms[g] = CanonicalForm(graphs[g], node_kind_cost);
  }
  for (size_t g = 0; g < graphs.size(); ++g) out.first_of_form.emplace(out.forms[g], g);
  return out;
}

// Trains the cluster model on the corpus' graphs, reporting the prototype, embedding, PCA and
// clustering stages (0.15 to 0.8) and checking for cancellation before and after the edit
// distances.
absl::StatusOr<MotionModel> TrainClusterModel(const TrainingCorpus& corpus, size_t distinct,
                                              const TrainParams& params,
                                              const MotionModelOptions& model_options,
                                              GedCache* cache, const ProgressSink& progress,
                                              const CancelCheck& cancelled) {
  ReportProgress(progress, TrainStage::kPrototypes, 0.15,
                 absl::StrCat("choosing up to ", params.max_prototypes, " prototypes among ",
                              distinct, " distinct graphs (", corpus.graphs.size(),
                              " key frames of ", corpus.sequences.size(), " animations)"));
  GALLOP_RETURN_IF_ERROR(CheckNotCancelled(cancelled));
  ReportProgress(progress, TrainStage::kEmbedding, 0.2,
                 absl::StrCat("embedding ", distinct, " distinct graphs against ",
                              std::min<size_t>(distinct, params.max_prototypes),
                              " prototypes (graph edit distances)"));
  GALLOP_ASSIGN_OR_RETURN(MotionModel trained, MotionModel::Train(corpus.graphs, corpus.histograms,
                                                                  model_options, cache));
  GALLOP_RETURN_IF_ERROR(CheckNotCancelled(cancelled));
  const TrainingStats& stats = trained.stats();
  ReportProgress(progress, TrainStage::kPca, 0.75,
                 absl::StrFormat("PCA kept %d components (%.1f%% of the variance); %d prototypes",
                                 stats.pca_components, 100 * stats.explained_variance,
                                 static_cast<int>(trained.prototypes().size())));
  ReportProgress(progress, TrainStage::kClustering, 0.8,
                 absl::StrFormat("k-means: %d clusters (%d asked), inertia %.4g (restart %d)",
                                 stats.num_clusters, stats.num_clusters_requested, stats.inertia,
                                 stats.best_restart));
  return trained;
}

// Each training animation's label sequence and self-score. The training labels are the labels
// (Label() of a training graph equals its training label), so only the self-scores are computed.
std::vector<storage::AnimationLabels> LabelTrainingSequences(
    const std::vector<TrainingCorpus::Sequence>& sequences, const MotionModel& trained) {
  std::vector<storage::AnimationLabels> labels(sequences.size());
  const std::vector<int>& training_labels = trained.training_labels();
#pragma omp parallel for schedule(dynamic, 16)
  for (size_t s = 0; s < sequences.size(); ++s) {
    const auto begin = training_labels.begin() + static_cast<std::ptrdiff_t>(sequences[s].begin);
    const std::vector<int> seq(begin, begin + static_cast<std::ptrdiff_t>(sequences[s].count));
    labels[s].animation_id = sequences[s].id;
    labels[s].labels.assign(seq.begin(), seq.end());
    labels[s].self_score = SmithWatermanScore(seq, seq, trained.scoring());
  }
  return labels;
}

// The ModelInfo of a model just trained on `trained_on` animations, without its version and
// training time; each cluster's distinct graph count comes from the training labels and `forms`.
ModelInfo DescribeTrainedModel(const MotionModel& trained, const TrainParams& params,
                               int64_t trained_on, const GraphForms& forms) {
  const TrainingStats& stats = trained.stats();
  ModelInfo info;
  info.trained_on_animations = trained_on;
  info.trained_on_graphs = static_cast<int64_t>(forms.first_of_form.size());
  info.num_clusters = trained.num_clusters();
  info.num_prototypes = static_cast<int>(trained.prototypes().size());
  info.pca_components = stats.pca_components;
  info.explained_variance = stats.explained_variance;
  info.gap_cost = trained.scoring().gap;
  info.params = params;
  const std::vector<int>& training_labels = trained.training_labels();
  std::vector<absl::flat_hash_set<size_t>> members(info.num_clusters);
  for (size_t g = 0; g < forms.forms.size(); ++g) {
    members[training_labels[g]].insert(forms.first_of_form.at(forms.forms[g]));
  }
  for (const auto& m : members) info.cluster_graphs.push_back(static_cast<int64_t>(m.size()));
  return info;
}

}  // namespace

absl::Status ValidateTrainParams(const TrainParams& params) {
  if (params.num_clusters < 2 || params.num_clusters > 64) {
    return absl::InvalidArgumentError(
        absl::StrCat("num_clusters is ", params.num_clusters, ", expected 2..64"));
  }
  if (!(params.pca_variance > 0 && params.pca_variance <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("pca_variance is ", params.pca_variance, ", expected (0, 1]"));
  }
  if (params.max_prototypes < 1 || params.max_prototypes > 4096) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_prototypes is ", params.max_prototypes, ", expected 1..4096"));
  }
  return absl::OkStatus();
}

SequenceLabels LabelKeyFrames(const MotionModel& model, GedCache* cache,
                              absl::Span<const KeyFrame> key_frames) {
  std::vector<Graph> graphs;
  graphs.reserve(key_frames.size());
  for (const KeyFrame& k : key_frames) graphs.push_back(k.graph);
  const std::vector<int> labels = model.Label(graphs, cache);
  SequenceLabels out;
  out.labels.assign(labels.begin(), labels.end());
  out.self_score = SmithWatermanScore(labels, labels, model.scoring());
  return out;
}

storage::IndexedAnimation IndexEntryFor(int64_t id, const storage::NewAnimation& animation,
                                        const SequenceLabels& labels) {
  storage::IndexedAnimation entry;
  entry.animation_id = id;
  entry.name = animation.name;
  entry.tags = animation.tags;
  std::sort(entry.tags.begin(), entry.tags.end());
  entry.tags.erase(std::unique(entry.tags.begin(), entry.tags.end()), entry.tags.end());
  entry.num_frames = static_cast<int>(animation.frames.size());
  for (const KeyFrame& k : animation.evolving_graph.key_frames) {
    entry.key_frame_starts.push_back(k.first_frame);
  }
  entry.labels = labels.labels;
  entry.self_score = labels.self_score;
  entry.histogram_bins = animation.analysis.histogram_bins;
  entry.histograms = animation.analysis.histograms;
  entry.frame_rate = animation.frame_rate;
  return entry;
}

ModelManager::ModelManager(storage::Store* store, const ModelManagerOptions& options)
    : store_(store), options_(options), stale_model_(options.retrain_at_start) {}

ModelManager::~ModelManager() { Stop(); }

absl::StatusOr<std::unique_ptr<ModelManager>> ModelManager::Create(
    storage::Store* store, const ModelManagerOptions& options) {
  if (options.min_train_animations < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_train_animations is ", options.min_train_animations, ", expected >= 2"));
  }
  if (!(options.retrain_factor == 0 || options.retrain_factor > 1) ||
      !std::isfinite(options.retrain_factor)) {
    return absl::InvalidArgumentError(absl::StrCat("retrain_factor is ", options.retrain_factor,
                                                   ", expected 0 (off) or a number > 1"));
  }
  if (options.keep_models < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("keep_models is ", options.keep_models, ", expected >= 1"));
  }
  GALLOP_RETURN_IF_ERROR(ValidateTrainParams(options.default_params));
  std::unique_ptr<ModelManager> manager(new ModelManager(store, options));
  GALLOP_RETURN_IF_ERROR(manager->Load());
  manager->background_ = std::thread([m = manager.get()] { m->BackgroundLoop(); });
  manager->MaybeRequestTraining();
  return manager;
}

absl::Status ModelManager::Load() {
  // Read before anything else: a change committed meanwhile is then applied again by CatchUp
  // (harmless) rather than missed.
  GALLOP_ASSIGN_OR_RETURN(const int64_t seq, store_->LatestChange());
  GALLOP_ASSIGN_OR_RETURN(const int64_t count, store_->CountAnimations());
  corpus_ = count;
  GALLOP_ASSIGN_OR_RETURN(std::shared_ptr<ServingState> state, LoadActiveState());
  {
    absl::MutexLock follow(&follow_mu_);
    applied_seq_ = seq;
  }
  absl::MutexLock lock(&mu_);
  state_ = std::move(state);
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<ServingState>> ModelManager::LoadActiveState() {
  auto state = std::make_shared<ServingState>();
  GALLOP_ASSIGN_OR_RETURN(state->index, LabelIndex::Build(0, {}));
  absl::StatusOr<storage::ModelRecord> active = store_->GetActiveModel();
  if (absl::IsNotFound(active.status())) return state;
  GALLOP_RETURN_IF_ERROR(active.status());
  absl::StatusOr<MotionModel> model = MotionModel::Deserialize(active->blob);
  if (!model.ok()) {
    return absl::DataLossError(absl::StrCat("active model version ", active->version,
                                            " does not decode: ", model.status().message()));
  }
  auto shared = std::make_shared<const MotionModel>(*std::move(model));
  state->version = active->version;
  state->model = shared;
  state->cache = std::make_shared<GedCache>(shared->options().ged);
  state->info = InfoFrom(*active, *shared);
  GALLOP_RETURN_IF_ERROR(LabelStragglers(state->version, *shared, state->cache.get()));
  GALLOP_ASSIGN_OR_RETURN(std::vector<storage::IndexedAnimation> sequences,
                          store_->LoadLabelSequences(state->version));
  GALLOP_ASSIGN_OR_RETURN(state->index, LabelIndex::Build(state->version, std::move(sequences)));
  return state;
}

int64_t ModelManager::applied_change() const {
  absl::MutexLock follow(&follow_mu_);
  return applied_seq_;
}

absl::Status ModelManager::CatchUp() {
  absl::MutexLock follow(&follow_mu_);
  bool applied = false;
  while (true) {
    GALLOP_ASSIGN_OR_RETURN(const std::vector<storage::Change> changes,
                            store_->ChangesSince(applied_seq_, kChangeBatch));
    for (const storage::Change& change : changes) {
      GALLOP_RETURN_IF_ERROR(
          Annotate(ApplyChange(change), absl::StrCat("applying change ", change.seq)));
      applied_seq_ = change.seq;
      applied = true;
    }
    if (changes.size() < static_cast<size_t>(kChangeBatch)) break;
  }
  if (applied) {
    GALLOP_ASSIGN_OR_RETURN(const int64_t count, store_->CountAnimations());
    corpus_ = count;
    MaybeRequestTraining();
  }
  return absl::OkStatus();
}

absl::Status ModelManager::ApplyChange(const storage::Change& change) {
  switch (change.kind) {
    case storage::ChangeKind::kInsert:
      return ApplyStoredAnimation(change.subject, /*reanalysed=*/false);
    case storage::ChangeKind::kAnalysis:
      return ApplyStoredAnimation(change.subject, /*reanalysed=*/true);
    case storage::ChangeKind::kDelete: {
      absl::ReaderMutexLock switch_lock(&switch_mu_);
      RemoveFromIndex(change.subject);
      return absl::OkStatus();
    }
    case storage::ChangeKind::kMetadata:
      return ApplyMetadata(change.subject);
    case storage::ChangeKind::kModel:
      return ReloadActiveModel();
  }
  return absl::OkStatus();
}

absl::Status ModelManager::ApplyStoredAnimation(int64_t id, bool reanalysed) {
  absl::ReaderMutexLock switch_lock(&switch_mu_);
  const std::shared_ptr<const ServingState> current = state();
  if (current->model == nullptr) return absl::OkStatus();
  if (!reanalysed && current->index->Find(id).has_value()) return absl::OkStatus();
  absl::StatusOr<std::optional<storage::IndexedAnimation>> entry =
      store_->LoadLabelSequence(current->version, id);
  // The served version was pruned: a newer one is active and its change follows.
  if (absl::IsNotFound(entry.status())) return absl::OkStatus();
  GALLOP_RETURN_IF_ERROR(entry.status());
  if (!entry->has_value()) {
    // Written under an older version (its replica had not switched yet), or re-analysed: label
    // it with the served one. Every replica that gets here writes the same labels.
    absl::StatusOr<EvolvingGraph> graph = store_->GetEvolvingGraph(id, storage::Detail::kSummary);
    if (absl::IsNotFound(graph.status())) {
      RemoveFromIndex(id);  // deleted since; its own change follows
      return absl::OkStatus();
    }
    GALLOP_RETURN_IF_ERROR(graph.status());
    SequenceLabels labels =
        LabelKeyFrames(*current->model, LabellingCache(*current), graph->key_frames);
    const storage::AnimationLabels sequence{id, std::move(labels.labels), labels.self_score};
    GALLOP_RETURN_IF_ERROR(store_->PutLabelSequences(current->version, {&sequence, 1}).status());
    GALLOP_ASSIGN_OR_RETURN(entry, store_->LoadLabelSequence(current->version, id));
    if (!entry->has_value()) {
      RemoveFromIndex(id);
      return absl::OkStatus();
    }
  }
  absl::MutexLock index_lock(&index_mu_);
  const std::shared_ptr<const ServingState> latest = state();
  GALLOP_ASSIGN_OR_RETURN(std::shared_ptr<const LabelIndex> index,
                          latest->index->WithAnimation(**entry));
  auto next = std::make_shared<ServingState>(*latest);
  next->index = std::move(index);
  absl::MutexLock lock(&mu_);
  PublishLocked(std::move(next));
  return absl::OkStatus();
}

void ModelManager::RemoveFromIndex(int64_t id) {
  absl::MutexLock index_lock(&index_mu_);
  const std::shared_ptr<const ServingState> latest = state();
  if (!latest->index->Find(id).has_value()) return;
  auto next = std::make_shared<ServingState>(*latest);
  next->index = latest->index->WithoutAnimation(id);
  absl::MutexLock lock(&mu_);
  PublishLocked(std::move(next));
}

absl::Status ModelManager::ReloadActiveModel() {
  absl::WriterMutexLock switch_lock(&switch_mu_);
  absl::StatusOr<storage::ModelRecord> active = store_->GetActiveModel();
  if (absl::IsNotFound(active.status())) return absl::OkStatus();
  GALLOP_RETURN_IF_ERROR(active.status());
  // This process's own switch, or one already loaded.
  if (active->version == state()->version) return absl::OkStatus();
  const absl::Time start = absl::Now();
  GALLOP_ASSIGN_OR_RETURN(std::shared_ptr<ServingState> next, LoadActiveState());
  spdlog::info(
      "model: switched to version {} (committed by another replica; {} animations "
      "indexed) in {:.2f} s",
      next->version, next->index->size(), SecondsSince(start));
  absl::MutexLock lock(&mu_);
  PublishLocked(std::move(next));
  stale_model_ = false;
  failed_at_corpus_.reset();
  last_auto_error_ = absl::OkStatus();
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<storage::TrainingLock>> ModelManager::LockTraining() {
  GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<storage::TrainingLock> lock, store_->TryLockTraining());
  if (absl::Status caught_up = CatchUp(); !caught_up.ok()) {
    spdlog::warn("model: catching up before the training: {}", caught_up.ToString());
  }
  return lock;
}

std::shared_ptr<const ServingState> ModelManager::state() const {
  absl::MutexLock lock(&mu_);
  return state_;
}

void ModelManager::PublishLocked(std::shared_ptr<const ServingState> state) {
  state_ = std::move(state);
  changed_.SignalAll();
}

GedCache* ModelManager::LabellingCache(const ServingState& state) const {
  if (state.cache == nullptr || state.cache->size() >= options_.max_cache_pairs) return nullptr;
  return state.cache.get();
}

bool ModelManager::TrainingDueLocked() const {
  const int64_t corpus = corpus_.load();
  if (corpus < options_.min_train_animations) return false;
  if (failed_at_corpus_.has_value() && *failed_at_corpus_ == corpus) return false;
  if (state_->version == 0) return options_.auto_train;
  if (stale_model_) return true;
  if (options_.retrain_factor <= 0) return false;
  return static_cast<double>(corpus) >=
         options_.retrain_factor * static_cast<double>(state_->info.trained_on_animations);
}

absl::Status ModelManager::NoModelErrorLocked() const {
  const int64_t corpus = corpus_.load();
  if (corpus < options_.min_train_animations) {
    return NeedAnimations(options_.min_train_animations, corpus);
  }
  if (failed_at_corpus_.has_value()) {
    return WithReason(absl::FailedPreconditionError(absl::StrCat(
                          "no cluster model: the automatic training on ", *failed_at_corpus_,
                          " animations failed (", last_auto_error_.message(),
                          "); ingest more animations or call TrainModel")),
                      "MODEL_NOT_TRAINED");
  }
  return WithReason(
      absl::FailedPreconditionError("no cluster model has been trained yet; call TrainModel"),
      "MODEL_NOT_TRAINED");
}

void ModelManager::MaybeRequestTraining() {
  absl::MutexLock lock(&mu_);
  if (!stop_ && !training_ && TrainingDueLocked()) {
    requested_ = true;
    changed_.SignalAll();
  }
}

bool ModelManager::training() const {
  absl::MutexLock lock(&mu_);
  return training_;
}

bool ModelManager::WaitUntilIdle(absl::Time deadline) {
  absl::MutexLock lock(&mu_);
  while (training_ || requested_ || (!stop_ && TrainingDueLocked())) {
    if (changed_.WaitWithDeadline(&mu_, deadline)) return false;
  }
  return true;
}

absl::StatusOr<std::shared_ptr<const ServingState>> ModelManager::AwaitModel(
    absl::Time deadline, const CancelCheck& cancelled) {
  absl::MutexLock lock(&mu_);
  while (true) {
    if (state_->model != nullptr) return state_;
    if (stop_) return absl::UnavailableError("the server is shutting down");
    // ABORTED: another replica holds the training lock; its model arrives through CatchUp.
    if (!training_ && !requested_ && !TrainingDueLocked() && !absl::IsAborted(last_auto_error_)) {
      return NoModelErrorLocked();
    }
    if (cancelled && cancelled()) {
      return absl::CancelledError("cancelled while waiting for the first model");
    }
    const absl::Time now = absl::Now();
    if (now >= deadline) {
      return absl::DeadlineExceededError("deadline passed while the first model was training");
    }
    changed_.WaitWithDeadline(&mu_, std::min(deadline, now + absl::Milliseconds(100)));
  }
}

absl::StatusOr<CommitResult> ModelManager::CommitAnimation(storage::NewAnimation animation) {
  CommitResult result;
  {
    absl::ReaderMutexLock switch_lock(&switch_mu_);
    const std::shared_ptr<const ServingState> current = state();
    SequenceLabels labels;
    if (current->model != nullptr) {
      const absl::Time start = absl::Now();
      labels = LabelKeyFrames(*current->model, LabellingCache(*current),
                              animation.evolving_graph.key_frames);
      result.labelling_seconds = SecondsSince(start);
      animation.model_version = current->version;
      animation.labels = storage::AnimationLabels{0, labels.labels, labels.self_score};
      animation.analysis.timings.push_back({"labelling", result.labelling_seconds});
    }
    const absl::Time store_start = absl::Now();
    GALLOP_ASSIGN_OR_RETURN(result.inserted, store_->InsertAnimation(animation));
    result.store_seconds = SecondsSince(store_start);
    if (result.inserted.already_existed) return result;
    ++corpus_;
    result.model_version = current->version;
    if (current->model != nullptr) {
      const storage::IndexedAnimation entry = IndexEntryFor(result.inserted.id, animation, labels);
      absl::MutexLock index_lock(&index_mu_);
      // No switch can run while switch_mu_ is shared, so the version is still current->version;
      // other commits may have replaced the index since `current` was read, hence state().
      const std::shared_ptr<const ServingState> latest = state();
      absl::StatusOr<std::shared_ptr<const LabelIndex>> index = latest->index->WithAnimation(entry);
      if (!index.ok()) {
        // The labels came from the model itself, so this is a bug; the row is stored and the
        // next start reloads it from the database.
        return absl::InternalError(
            absl::StrCat("animation ", result.inserted.id,
                         " stored but not indexed: ", index.status().message()));
      }
      auto next = std::make_shared<ServingState>(*latest);
      next->index = *std::move(index);
      absl::MutexLock lock(&mu_);
      PublishLocked(std::move(next));
    }
  }
  MaybeRequestTraining();
  return result;
}

absl::Status ModelManager::DeleteAnimation(int64_t id) {
  {
    absl::ReaderMutexLock switch_lock(&switch_mu_);
    GALLOP_RETURN_IF_ERROR(store_->DeleteAnimation(id));
    --corpus_;
    RemoveFromIndex(id);
  }
  MaybeRequestTraining();
  return absl::OkStatus();
}

absl::StatusOr<storage::AnimationRecord> ModelManager::UpdateAnimation(
    int64_t id, const storage::AnimationUpdate& update) {
  // Shared like a commit: a model switch rebuilds the index from the store, so it either sees
  // the update in the store or runs after the index below was updated.
  absl::ReaderMutexLock switch_lock(&switch_mu_);
  GALLOP_ASSIGN_OR_RETURN(storage::AnimationRecord record, store_->UpdateAnimation(id, update));
  PublishMetadata(record);
  return record;
}

absl::Status ModelManager::ApplyMetadata(int64_t id) {
  absl::ReaderMutexLock switch_lock(&switch_mu_);
  absl::StatusOr<storage::AnimationRecord> record = store_->GetAnimation(id);
  if (absl::IsNotFound(record.status())) return absl::OkStatus();  // deleted since
  GALLOP_RETURN_IF_ERROR(record.status());
  PublishMetadata(*record);
  return absl::OkStatus();
}

void ModelManager::PublishMetadata(const storage::AnimationRecord& record) {
  const int64_t id = record.id;
  absl::MutexLock index_lock(&index_mu_);
  const std::shared_ptr<const ServingState> latest = state();
  if (latest->index->Find(id).has_value()) {
    auto next = std::make_shared<ServingState>(*latest);
    next->index = latest->index->WithMetadata(id, record.name, record.tags);
    absl::MutexLock lock(&mu_);
    PublishLocked(std::move(next));
  }
}

absl::Status ModelManager::LabelStragglers(int64_t version, const MotionModel& model,
                                           GedCache* cache) {
  GALLOP_ASSIGN_OR_RETURN(const std::vector<int64_t> ids, store_->ListUnlabelled(version));
  std::vector<storage::AnimationLabels> batch;
  for (size_t i = 0; i < ids.size(); ++i) {
    absl::StatusOr<EvolvingGraph> graph =
        store_->GetEvolvingGraph(ids[i], storage::Detail::kSummary);
    if (absl::IsNotFound(graph.status())) continue;  // deleted since it was listed
    GALLOP_RETURN_IF_ERROR(graph.status());
    SequenceLabels labels = LabelKeyFrames(model, cache, graph->key_frames);
    batch.push_back({ids[i], std::move(labels.labels), labels.self_score});
    if (batch.size() == kStragglerBatch) {
      GALLOP_RETURN_IF_ERROR(store_->PutLabelSequences(version, batch).status());
      batch.clear();
    }
  }
  if (!batch.empty()) GALLOP_RETURN_IF_ERROR(store_->PutLabelSequences(version, batch).status());
  return absl::OkStatus();
}

absl::StatusOr<ModelInfo> ModelManager::Train(const TrainParams& params,
                                              const ProgressSink& progress,
                                              const CancelCheck& cancelled) {
  GALLOP_RETURN_IF_ERROR(ValidateTrainParams(params));
  {
    absl::MutexLock lock(&mu_);
    if (stop_) return absl::UnavailableError("the server is shutting down");
    if (training_) {
      return absl::AbortedError("another training is running; retry when it has finished");
    }
    training_ = true;
    changed_.SignalAll();
  }
  absl::StatusOr<std::unique_ptr<storage::TrainingLock>> lock = LockTraining();
  if (!lock.ok()) {
    EndTraining(false);
    return lock.status();
  }
  absl::StatusOr<ModelInfo> result = RunTraining(params, progress, cancelled);
  lock->reset();
  EndTraining(result.ok());
  return result;
}

void ModelManager::EndTraining(bool trained) {
  {
    absl::MutexLock lock(&mu_);
    training_ = false;
    if (trained) stale_model_ = false;
    changed_.SignalAll();
  }
  MaybeRequestTraining();
}

// A lock held elsewhere (ABORTED) is retried every kLockRetryInterval until this replica either
// gets it or switches to the model the holder commits: the holder may also end without a model
// (stopped, failed), and a replica that gave up would then wait for one for ever. Any other
// refusal is final for this corpus size, as a failed training is.
void ModelManager::NoteLockRefused(int64_t corpus, const absl::Status& refused) {
  absl::MutexLock guard(&mu_);
  const bool elsewhere = absl::IsAborted(refused);
  if (!elsewhere || !absl::IsAborted(last_auto_error_)) {
    spdlog::info("model: automatic training on {} animations not started: {}", corpus,
                 std::string(refused.message()));
  }
  last_auto_error_ = refused;
  if (!elsewhere) {
    failed_at_corpus_ = corpus_.load();
    return;
  }
  mu_.AwaitWithTimeout(absl::Condition(&stop_), kLockRetryInterval);
}

void ModelManager::BackgroundLoop() {
  while (true) {
    TrainParams params;
    int64_t corpus = 0;
    {
      absl::MutexLock lock(&mu_);
      mu_.Await(absl::Condition(
          +[](ModelManager* m) ABSL_EXCLUSIVE_LOCKS_REQUIRED(m->mu_) {
            return m->stop_ || (m->requested_ && !m->training_);
          },
          this));
      if (stop_) return;
      requested_ = false;
      if (!TrainingDueLocked()) continue;
      params = state_->version != 0 ? state_->info.params : options_.default_params;
      corpus = corpus_.load();
      training_ = true;
      changed_.SignalAll();
    }
    // Another replica may be training, or have trained what was due while this one waited.
    absl::StatusOr<std::unique_ptr<storage::TrainingLock>> lock = LockTraining();
    if (!lock.ok()) {
      NoteLockRefused(corpus, lock.status());
      EndTraining(false);
      continue;
    }
    bool still_due = false;
    {
      absl::MutexLock guard(&mu_);
      still_due = TrainingDueLocked();
    }
    if (!still_due) {
      lock->reset();
      EndTraining(false);
      continue;
    }
    const absl::Time start = absl::Now();
    spdlog::info("model: automatic training on {} stored animations started", corpus);
    absl::StatusOr<ModelInfo> trained =
        RunTraining(params, nullptr, [this] { return stopping_.load(); });
    lock->reset();
    if (trained.ok()) {
      spdlog::info(
          "model: version {} active, trained on {} animations ({} distinct graphs, K = {}) in "
          "{:.2f} s",
          trained->version, trained->trained_on_animations, trained->trained_on_graphs,
          trained->num_clusters, SecondsSince(start));
    } else if (!stopping_.load()) {
      spdlog::warn("model: automatic training on {} animations failed: {}", corpus,
                   trained.status().ToString());
      absl::MutexLock lock(&mu_);
      failed_at_corpus_ = corpus_.load();
      last_auto_error_ = trained.status();
    }
    EndTraining(trained.ok());
  }
}

void ModelManager::Stop() {
  stopping_ = true;
  {
    absl::MutexLock lock(&mu_);
    stop_ = true;
    changed_.SignalAll();
  }
  if (background_.joinable()) background_.join();
}

absl::StatusOr<ModelInfo> ModelManager::RunTraining(const TrainParams& params,
                                                    const ProgressSink& progress,
                                                    const CancelCheck& cancelled) {
  // Loading: one consistent list of ids, then each evolving graph. Animations deleted in
  // between are skipped; ones ingested later are caught up before the switch.
  ReportProgress(progress, TrainStage::kLoading, 0, "listing the stored animations");
  GALLOP_ASSIGN_OR_RETURN(const std::vector<int64_t> ids, ListAnimationIds(*store_));
  if (static_cast<int64_t>(ids.size()) < options_.min_train_animations) {
    return NeedAnimations(options_.min_train_animations, static_cast<int64_t>(ids.size()));
  }
  const MotionModelOptions model_options = ModelOptionsFor(options_.model_base, params);
  GALLOP_ASSIGN_OR_RETURN(
      const TrainingCorpus corpus,
      LoadTrainingCorpus(*store_, ids, model_options.frame_codes > 0, progress, cancelled));
  const int64_t trained_on = static_cast<int64_t>(corpus.sequences.size());
  if (trained_on < options_.min_train_animations) {
    return NeedAnimations(options_.min_train_animations, trained_on);
  }

  const GraphForms forms = DistinctGraphs(corpus.graphs, model_options.ged.node_kind_cost);
  auto cache = std::make_shared<GedCache>(model_options.ged);
  GALLOP_ASSIGN_OR_RETURN(MotionModel trained,
                          TrainClusterModel(corpus, forms.first_of_form.size(), params,
                                            model_options, cache.get(), progress, cancelled));

  std::vector<storage::AnimationLabels> labels = LabelTrainingSequences(corpus.sequences, trained);
  ModelInfo info = DescribeTrainedModel(trained, params, trained_on, forms);
  ReportProgress(progress, TrainStage::kLabelling, 0.85,
                 absl::StrCat("labelled ", corpus.sequences.size(), " animations (",
                              corpus.graphs.size(), " key frames)"));
  GALLOP_RETURN_IF_ERROR(CheckNotCancelled(cancelled));

  // Storing: model and labels in one transaction, inactive; catch up on animations ingested
  // meanwhile; then, under the exclusive lock, the last stragglers, the index, and the switch.
  ReportProgress(progress, TrainStage::kStoring, 0.9,
                 absl::StrCat("writing the model and ", labels.size(), " label sequences"));
  GALLOP_ASSIGN_OR_RETURN(const storage::InsertedModel inserted,
                          InsertInactiveModel(trained, labels, info));
  info.version = inserted.version;
  labels.clear();
  auto model = std::make_shared<const MotionModel>(std::move(trained));
  GALLOP_RETURN_IF_ERROR(CheckNotCancelled(cancelled));
  GALLOP_RETURN_IF_ERROR(SwitchToModel(model, cache, cancelled, &info));
  ReportProgress(progress, TrainStage::kDone, 1,
                 absl::StrCat("model version ", info.version, " is active (", info.num_clusters,
                              " clusters, ", trained_on, " animations)"));
  return info;
}

absl::StatusOr<storage::InsertedModel> ModelManager::InsertInactiveModel(
    const MotionModel& trained, const std::vector<storage::AnimationLabels>& labels,
    const ModelInfo& info) {
  storage::NewModel record;
  record.blob = trained.Serialize();
  record.trained_on_animations = info.trained_on_animations;
  record.metadata_json = MetadataJson(info, options_.method_name);
  record.keep_versions = options_.keep_models;
  GALLOP_ASSIGN_OR_RETURN(const storage::InsertedModel inserted,
                          store_->InsertModel(record, labels, /*activate=*/false));
  if (inserted.pruned_versions > 0) {
    spdlog::info("model: deleted {} old versions and their labels (keeping the newest {})",
                 inserted.pruned_versions, options_.keep_models);
  }
  return inserted;
}

absl::Status ModelManager::SwitchToModel(std::shared_ptr<const MotionModel> model,
                                         std::shared_ptr<GedCache> cache,
                                         const CancelCheck& cancelled, ModelInfo* info) {
  const int64_t version = info->version;
  GALLOP_RETURN_IF_ERROR(LabelStragglers(version, *model, cache.get()));
  absl::WriterMutexLock switch_lock(&switch_mu_);
  GALLOP_RETURN_IF_ERROR(LabelStragglers(version, *model, cache.get()));
  GALLOP_RETURN_IF_ERROR(CheckNotCancelled(cancelled));
  GALLOP_ASSIGN_OR_RETURN(std::vector<storage::IndexedAnimation> indexed,
                          store_->LoadLabelSequences(version));
  GALLOP_ASSIGN_OR_RETURN(std::shared_ptr<const LabelIndex> index,
                          LabelIndex::Build(version, std::move(indexed)));
  GALLOP_ASSIGN_OR_RETURN(const storage::ModelRecord stored, store_->GetModel(version));
  info->trained_at = stored.created_at;
  // The one step that makes the new version current, in the database and then in memory;
  // nothing after it can fail.
  GALLOP_RETURN_IF_ERROR(store_->ActivateModel(version));
  auto next = std::make_shared<ServingState>();
  next->version = version;
  next->model = std::move(model);
  next->cache = std::move(cache);
  next->index = std::move(index);
  next->info = *info;
  absl::MutexLock lock(&mu_);
  PublishLocked(std::move(next));
  failed_at_corpus_.reset();
  last_auto_error_ = absl::OkStatus();
  return absl::OkStatus();
}

}  // namespace gallop::server
