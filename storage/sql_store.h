// Internal to storage/: the Store methods over any SQL connection type with the interface of
// internal::Connection (sqlite_connection.h): Prepare/Statement with ?N parameters, Exec,
// QueryInt64, changes(), and BeginRead/BeginWrite found by argument-dependent lookup. The SQL
// is the common dialect of SQLite and PostgreSQL, so both backends run the same statements and
// give the same results and errors. How connections are lent (one writer behind a mutex, a
// pool, ...) is the backend's: it implements Writer() and Reader().
#ifndef GALLOP_STORAGE_SQL_STORE_H_
#define GALLOP_STORAGE_SQL_STORE_H_

#include <functional>
#include <string>
#include <utility>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "storage/store.h"

namespace gallop::storage {

template <typename Connection>
class SqlStore : public Store {
 public:
  // Test hook: the next InsertAnimation or ReplaceAnalysis fails with INTERNAL just before it
  // writes to `table`
  // ("animations", "animation_tags", "frames", "analyses", "temporal_segments",
  // "spatiotemporal_segments", "key_frames", "label_sequences"), after the earlier tables were
  // written in the same transaction. Empty disarms. One-shot.
  void FailNextInsertBeforeTableForTesting(std::string table);

  absl::StatusOr<InsertedAnimation> InsertAnimation(const NewAnimation& animation) override;
  absl::StatusOr<std::optional<int64_t>> FindByContentHash(
      const std::string& content_hash) override;
  absl::StatusOr<AnimationRecord> GetAnimation(int64_t id) override;
  absl::StatusOr<AnimationPage> ListAnimations(const ListRequest& request) override;
  absl::Status DeleteAnimation(int64_t id) override;
  absl::StatusOr<AnimationRecord> UpdateAnimation(int64_t id,
                                                  const AnimationUpdate& update) override;
  absl::StatusOr<int64_t> CountAnimations() override;
  absl::Status ReplaceAnalysis(int64_t id, const AnalysisRecord& analysis,
                               const EvolvingGraph& evolving_graph) override;
  absl::StatusOr<std::vector<StoredAnalysisOptions>> ListAnalysisOptions() override;
  absl::StatusOr<std::vector<std::string>> GetFrames(int64_t id) override;
  absl::StatusOr<std::string> GetFrame(int64_t id, int frame_index) override;
  absl::StatusOr<AnalysisRecord> GetAnalysis(int64_t id) override;
  absl::StatusOr<EvolvingGraph> GetEvolvingGraph(int64_t id, Detail detail) override;
  absl::StatusOr<InsertedModel> InsertModel(const NewModel& model,
                                            absl::Span<const AnimationLabels> labels,
                                            bool activate) override;
  absl::Status ActivateModel(int64_t version) override;
  absl::StatusOr<ModelRecord> GetActiveModel() override;
  absl::StatusOr<ModelRecord> GetModel(int64_t version) override;
  absl::StatusOr<int64_t> PutLabelSequences(int64_t version,
                                            absl::Span<const AnimationLabels> labels) override;
  absl::StatusOr<std::vector<IndexedAnimation>> LoadLabelSequences(int64_t version) override;
  absl::StatusOr<std::vector<int64_t>> ListUnlabelled(int64_t version) override;
  absl::StatusOr<std::vector<Change>> ChangesSince(int64_t after_seq, int limit) override;
  absl::StatusOr<int64_t> LatestChange() override;
  absl::StatusOr<std::optional<IndexedAnimation>> LoadLabelSequence(int64_t version,
                                                                    int64_t id) override;
  absl::StatusOr<std::map<std::string, int64_t>> CountRows() override;
  // One holder per store object, and per database when the backend's
  // LockTrainingAcrossProcesses() gives a lock.
  absl::StatusOr<std::unique_ptr<TrainingLock>> TryLockTraining() override;

 protected:
  // The backend's part of TryLockTraining: a lock other processes on the same database respect
  // (ABORTED when one of them holds it), or null when the backend has none.
  virtual absl::StatusOr<std::unique_ptr<TrainingLock>> LockTrainingAcrossProcesses() {
    return nullptr;
  }

  // A connection lent to one call; `release` runs when the lease ends (unlocks a mutex or
  // returns the connection to a pool).
  class Lease {
   public:
    Lease(Connection* connection, std::function<void()> release)
        : connection_(connection), release_(std::move(release)) {}
    Lease(Lease&& other) noexcept
        : connection_(std::exchange(other.connection_, nullptr)),
          release_(std::move(other.release_)) {}
    Lease& operator=(Lease&&) = delete;
    ~Lease() {
      if (connection_ != nullptr && release_) release_();
    }
    Connection& operator*() const { return *connection_; }

   private:
    Connection* connection_;
    std::function<void()> release_;
  };

  // The connection write transactions run on; blocks while it is lent elsewhere.
  virtual Lease Writer() = 0;
  // A connection for reads (may be the writer).
  virtual Lease Reader() = 0;

 private:
  template <typename Fn>
  auto WithReader(Fn&& fn) {
    Lease lease = Reader();
    return fn(*lease);
  }
  // The fault FailNextInsertBeforeTableForTesting asked for before writing `table`, once.
  absl::Status InjectedFault(absl::string_view table);

  absl::Mutex training_mu_;
  bool training_locked_ ABSL_GUARDED_BY(training_mu_) = false;
  absl::Mutex fault_mu_;
  std::string fail_before_table_ ABSL_GUARDED_BY(fault_mu_);
};

}  // namespace gallop::storage

#endif  // GALLOP_STORAGE_SQL_STORE_H_
