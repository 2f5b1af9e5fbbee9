// Crash consistency of gallopd: rounds of SIGKILL against a real server on a file database while
// one client streams uploads and another trains models, each followed by checks of the file as
// the crash left it and of a server restarted on it:
// - PRAGMA integrity_check says ok;
// - every upload the client saw acknowledged is stored complete (frame count, content hash,
//   every exported frame byte for byte), and so is every training the client saw finish;
// - every stored animation is one the client uploaded completely (its hash and frame count are
//   those of a whole upload), with no frame, analysis or key-frame row left over;
// - exactly one model is active, GetModel names it, and every animation is labelled under it.
// The kill points come from a fixed seed: a delay, a stage of the running training, or a few ms
// after an upload's last frame was sent (while it is analysed and committed). Timing still varies
// from run to run; the failure message names the round and its kill point.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "storage/content_hash.h"
#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop::testing {
namespace {

constexpr int kRounds = 20;
constexpr uint32_t kSeed = 13;
// A variant drops 0 to kMaxDropped frames from the end of a library animation and skips one of
// its frames 1 to kMaxSkipped (or none): (kMaxDropped + 1) (kMaxSkipped + 1) distinct uploads per
// animation, the shortest 16 - kMaxDropped - 1 = 5 frames long. Frame 0 stays: only the first
// frame of an encoded sequence carries the vertex ids the decoder maps points back with.
constexpr int kMaxDropped = 10;
constexpr int kMaxSkipped = 5;
// Bounds the wait for a kill point that never comes (e.g. a training finishing early).
constexpr auto kTriggerTimeout = std::chrono::seconds(20);

using Clock = std::chrono::steady_clock;

// One distinct upload: a library animation with some frames left out, so that its content hash
// differs from every other variant's.
struct Variant {
  std::string name;
  std::vector<std::string> frames;
  std::string content_hash;
};

// Every variant of the small library, the whole animations first (the preloaded corpus), the
// others in an order shuffled by kSeed.
std::vector<Variant> MakeVariants() {
  std::vector<Variant> whole, partial;
  for (int dropped = 0; dropped <= kMaxDropped; ++dropped) {
    for (int skipped = 0; skipped <= kMaxSkipped; ++skipped) {
      for (const SyntheticUpload& u : SmallLibrary()) {
        Variant v;
        v.name = absl::StrCat(u.name, "-", dropped, "-", skipped);
        for (size_t f = 0; f + dropped < u.frames.size(); ++f) {
          if (skipped == 0 || f != static_cast<size_t>(skipped)) v.frames.push_back(u.frames[f]);
        }
        v.content_hash = storage::ContentHash(v.frames);
        (dropped == 0 && skipped == 0 ? whole : partial).push_back(std::move(v));
      }
    }
  }
  std::shuffle(partial.begin(), partial.end(), std::mt19937(kSeed));
  whole.insert(whole.end(), partial.begin(), partial.end());
  return whole;
}

// Where a round kills the server.
struct KillPoint {
  enum class Kind { kAfterDelay, kDuringTrainingStage, kAfterUploadSent };
  Kind kind = Kind::kAfterDelay;
  // kAfterDelay: ms after the clients started.
  int delay_ms = 0;
  // kDuringTrainingStage: a TrainModelProgress stage the trainer has been told about.
  int stage = 0;
  // kAfterUploadSent: the how-manieth upload of the round that was sent completely, >= 1.
  int upload = 0;
  // Further wait once the event happened, ms.
  int extra_ms = 0;

  std::string ToString() const {
    switch (kind) {
      case Kind::kAfterDelay:
        return absl::StrCat(delay_ms, " ms after the start");
      case Kind::kDuringTrainingStage:
        return absl::StrCat(extra_ms, " ms after training stage ", stage);
      case Kind::kAfterUploadSent:
        return absl::StrCat(extra_ms, " ms after upload ", upload, " was sent");
    }
    return "";
  }
};

// Round r kills in the way r % 3 names (so each way comes up), training stages in turn, with
// random delays.
KillPoint DrawKillPoint(int round, std::mt19937& rng) {
  static constexpr int kStages[] = {v1::TrainModelProgress::STAGE_EMBEDDING,
                                    v1::TrainModelProgress::STAGE_LABELLING,
                                    v1::TrainModelProgress::STAGE_STORING};
  KillPoint k;
  k.kind = static_cast<KillPoint::Kind>(round % 3);
  k.stage = kStages[(round / 3) % 3];
  k.delay_ms = std::uniform_int_distribution<int>(100, 2000)(rng);
  k.upload = std::uniform_int_distribution<int>(1, 3)(rng);
  k.extra_ms = std::uniform_int_distribution<int>(0, 40)(rng);
  return k;
}

// What the clients saw, over every round.
struct Ledger {
  std::mutex mu;
  // Variant index -> the acknowledged animation id.
  std::map<int, int64_t> acknowledged;
  // Model versions whose training the client saw reach STAGE_DONE.
  std::vector<int64_t> trained;
};

// Events the kill point waits for, from the client threads of one round.
struct RoundEvents {
  std::atomic<bool> stop{false};
  std::atomic<int> uploads_sent{0};
  std::atomic<int> training_stage{0};
};

std::chrono::system_clock::time_point Deadline(int seconds) {
  return std::chrono::system_clock::now() + std::chrono::seconds(seconds);
}

// Streams one variant to Ingest; counts it in `events` once every frame is sent and the stream
// half-closed.
grpc::Status Upload(v1::Motion::Stub& stub, const Variant& v, RoundEvents& events,
                    v1::IngestResponse* response) {
  grpc::ClientContext context;
  context.set_deadline(Deadline(120));
  auto writer = stub.Ingest(&context, response);
  v1::IngestRequest header;
  header.mutable_header()->set_name(v.name);
  header.mutable_header()->set_frame_rate(24);
  bool sent = writer->Write(header);
  for (size_t f = 0; sent && f < v.frames.size(); ++f) {
    v1::IngestRequest frame;
    frame.set_frame(v.frames[f]);
    sent = writer->Write(frame);
  }
  if (sent && writer->WritesDone()) ++events.uploads_sent;
  return writer->Finish();
}

// Uploads variants from *next on until the round stops.
void RunUploader(v1::Motion::Stub& stub, const std::vector<Variant>& variants, size_t* next,
                 RoundEvents& events, Ledger& ledger) {
  while (!events.stop && *next < variants.size()) {
    const int index = static_cast<int>((*next)++);
    v1::IngestResponse response;
    const grpc::Status status = Upload(stub, variants[index], events, &response);
    if (status.ok()) {
      std::lock_guard<std::mutex> lock(ledger.mu);
      ledger.acknowledged[index] = response.animation_id();
    } else if (events.stop) {
      return;  // killed
    } else {
      ADD_FAILURE() << variants[index].name << ": " << status.error_code() << " "
                    << status.error_message();
    }
  }
}

// Trains one model after another until the round stops. Small K and few prototypes keep each
// training short (tens of ms on the preloaded corpus), so that kills land in every stage.
void RunTrainer(v1::Motion::Stub& stub, uint64_t seed, RoundEvents& events, Ledger& ledger) {
  while (!events.stop) {
    grpc::ClientContext context;
    context.set_deadline(Deadline(300));
    v1::TrainModelRequest request;
    request.set_num_clusters(6);
    request.set_max_prototypes(32);
    request.set_seed(seed++);
    auto reader = stub.TrainModel(&context, request);
    v1::TrainModelProgress progress;
    int64_t done = 0;
    while (reader->Read(&progress)) {
      events.training_stage = progress.stage();
      if (progress.stage() == v1::TrainModelProgress::STAGE_DONE) done = progress.model().version();
    }
    const grpc::Status status = reader->Finish();
    if (status.ok()) {
      std::lock_guard<std::mutex> lock(ledger.mu);
      ledger.trained.push_back(done);
    } else if (events.stop) {
      return;
    } else if (status.error_code() != grpc::ABORTED) {
      ADD_FAILURE() << "TrainModel: " << status.error_code() << " " << status.error_message();
      return;
    }
  }
}

// Blocks until the kill point has come (or kTriggerTimeout has passed).
void AwaitKillPoint(const KillPoint& k, const RoundEvents& events) {
  const auto start = Clock::now();
  const auto happened = [&] {
    switch (k.kind) {
      case KillPoint::Kind::kAfterDelay:
        return Clock::now() - start >= std::chrono::milliseconds(k.delay_ms);
      case KillPoint::Kind::kDuringTrainingStage:
        return events.training_stage.load() == k.stage;
      case KillPoint::Kind::kAfterUploadSent:
        return events.uploads_sent.load() >= k.upload;
    }
    return true;
  };
  while (!happened() && Clock::now() - start < kTriggerTimeout) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  if (k.kind != KillPoint::Kind::kAfterDelay) {
    std::this_thread::sleep_for(std::chrono::milliseconds(k.extra_ms));
  }
}

class CrashConsistencyTest : public ::testing::Test {
 protected:
  void TearDown() override {
    if (server_ != nullptr) {
      EXPECT_EQ(server_->Stop(), 0) << server_->Log();
    }
  }

  void StartServer() {
    GallopdOptions options;
    options.db = db_path().string();
    // The first model trains by itself once the preloaded library is in; later ones only when
    // the trainer asks, so that the trainings are the ones the test kills.
    options.args = {absl::StrCat("--min-train-animations=", SmallLibrary().size()),
                    "--retrain-factor=0"};
    std::string error;
    server_ = GallopdProcess::Start(GALLOPD_PATH, options, &error);
    ASSERT_NE(server_, nullptr) << error;
  }

  std::filesystem::path db_path() const { return dir_.path() / "gallop.db"; }

  // The single column of `sql` on the file as it is now.
  std::vector<std::string> Column(const std::string& sql) const {
    absl::StatusOr<std::vector<std::string>> column = QueryColumnReadOnly(db_path(), sql);
    EXPECT_THAT(column, IsOk());
    return column.ok() ? *column : std::vector<std::string>{};
  }

  // Checks of the file as the kill left it, before any server opens it again.
  void ExpectFileSound() const {
    EXPECT_EQ(Column("PRAGMA integrity_check"), std::vector<std::string>{"ok"});
    EXPECT_EQ(Column("SELECT count(*) FROM models WHERE is_active = 1"),
              std::vector<std::string>{"1"});
    // A training the client saw finish is kept; a later one may have replaced it.
    const std::vector<std::string> active =
        Column("SELECT version FROM models WHERE is_active = 1");
    if (!ledger_.trained.empty() && active.size() == 1) {
      EXPECT_GE(std::stoll(active[0]), ledger_.trained.back());
    }
    // The server keeps the newest --keep-models (default 3) versions: a training the client saw
    // finish is there unless that many newer versions replaced it.
    constexpr int64_t kKeptModels = 3;
    for (int64_t version : ledger_.trained) {
      const std::vector<std::string> same =
          Column(absl::StrCat("SELECT count(*) FROM models WHERE version = ", version));
      const std::vector<std::string> newer =
          Column(absl::StrCat("SELECT count(*) FROM models WHERE version > ", version));
      if (same.size() != 1 || newer.size() != 1) continue;  // Column() failed the test already
      EXPECT_TRUE(same[0] == "1" || std::stoll(newer[0]) >= kKeptModels)
          << "trained model version " << version << " is missing";
    }
  }

  // The frames ExportAnimation streams for `id`; empty on error.
  std::vector<std::string> Export(v1::Motion::Stub& stub, int64_t id) const {
    grpc::ClientContext context;
    context.set_deadline(Deadline(60));
    v1::ExportAnimationRequest request;
    request.set_id(id);
    auto reader = stub.ExportAnimation(&context, request);
    std::vector<std::string> frames;
    v1::ExportAnimationResponse message;
    while (reader->Read(&message)) {
      if (message.has_frame()) frames.push_back(message.frame());
    }
    const grpc::Status status = reader->Finish();
    EXPECT_THAT(status, IsOk()) << "export " << id;
    return status.ok() ? frames : std::vector<std::string>{};
  }

  // Every acknowledged upload is stored whole.
  void ExpectAcknowledgedComplete(v1::Motion::Stub& stub) const {
    for (const auto& [index, id] : ledger_.acknowledged) {
      const Variant& v = variants_[index];
      grpc::ClientContext context;
      context.set_deadline(Deadline(60));
      v1::GetAnimationRequest request;
      request.set_id(id);
      v1::Animation animation;
      const grpc::Status status = stub.GetAnimation(&context, request, &animation);
      ASSERT_THAT(status, IsOk()) << v.name << " (id " << id << ") was acknowledged";
      EXPECT_EQ(animation.summary().frames(), static_cast<int>(v.frames.size())) << v.name;
      EXPECT_EQ(animation.content_hash(), v.content_hash) << v.name;
      const std::vector<std::string> exported = Export(stub, id);
      EXPECT_EQ(storage::ContentHash(exported), v.content_hash) << v.name;
      EXPECT_TRUE(exported == v.frames) << v.name << ": exported frames differ from the upload";
    }
  }

  // Every stored animation is a whole upload, stored once, with nothing left over around it.
  // Returns the number stored.
  int64_t ExpectOnlyWholeUploadsStored(v1::Motion::Stub& stub) const {
    std::map<std::string, const Variant*> by_hash;
    for (const Variant& v : variants_) by_hash[v.content_hash] = &v;
    std::set<std::string> seen;
    int64_t animations = 0, frames = 0, key_frames = 0;
    std::string token;
    do {
      grpc::ClientContext context;
      context.set_deadline(Deadline(60));
      v1::ListAnimationsRequest request;
      request.set_page_size(100);
      request.set_page_token(token);
      v1::ListAnimationsResponse page;
      const grpc::Status status = stub.ListAnimations(&context, request, &page);
      EXPECT_THAT(status, IsOk());
      if (!status.ok()) return animations;
      for (const v1::Animation& a : page.animations()) {
        ++animations;
        frames += a.summary().frames();
        key_frames += a.summary().key_frames();
        EXPECT_TRUE(seen.insert(a.content_hash()).second) << a.name() << " is stored twice";
        const auto v = by_hash.find(a.content_hash());
        if (v == by_hash.end()) {
          ADD_FAILURE() << "id " << a.id() << " (" << a.name() << ", " << a.summary().frames()
                        << " frames) matches no whole upload";
          continue;
        }
        EXPECT_EQ(a.summary().frames(), static_cast<int>(v->second->frames.size())) << a.name();
      }
      token = page.next_page_token();
    } while (!token.empty());
    const std::map<std::string, int64_t> rows = CountRowsReadOnly(db_path());
    EXPECT_EQ(rows.at("animations"), animations);
    EXPECT_EQ(rows.at("analyses"), animations);
    EXPECT_EQ(rows.at("frames"), frames);
    EXPECT_EQ(rows.at("key_frames"), key_frames);
    return animations;
  }

  // One active model, the one GetModel and Query use, labelling every stored animation.
  void ExpectOneActiveModelLabellingAll(v1::Motion::Stub& stub, int64_t animations) const {
    const std::vector<std::string> active =
        Column("SELECT version FROM models WHERE is_active = 1");
    ASSERT_EQ(active.size(), 1u);
    grpc::ClientContext context;
    context.set_deadline(Deadline(60));
    v1::Model model;
    const grpc::Status status = stub.GetModel(&context, v1::GetModelRequest(), &model);
    ASSERT_THAT(status, IsOk());
    EXPECT_EQ(absl::StrCat(model.version()), active[0]);
    EXPECT_EQ(Column("SELECT count(*) FROM label_sequences WHERE model_version = " + active[0]),
              std::vector<std::string>{absl::StrCat(animations)});
    v1::QueryResponse response;
    const grpc::Status query = QueryById(stub, ledger_.acknowledged.begin()->second, 1, &response);
    ASSERT_THAT(query, IsOk());
    EXPECT_EQ(response.model_version(), model.version());
    EXPECT_EQ(response.candidates(), animations);
  }

  // Uploads the untrimmed library and waits for the first model.
  void Preload() {
    auto stub = server_->NewStub();
    RoundEvents events;
    size_t next = 0;
    const size_t whole = SmallLibrary().size();
    std::vector<Variant> library(variants_.begin(), variants_.begin() + whole);
    RunUploader(*stub, library, &next, events, ledger_);
    ASSERT_EQ(ledger_.acknowledged.size(), whole);
    next_variant_ = whole;
    v1::QueryResponse response;
    const grpc::Status status =
        QueryById(*stub, ledger_.acknowledged.begin()->second, 1, &response);
    ASSERT_THAT(status, IsOk());
  }

  // Clients on a running server, a kill at `k`, then the clients' end.
  void RunAndKill(const KillPoint& k, int round) {
    auto upload_stub = server_->NewStub();
    auto train_stub = server_->NewStub();
    RoundEvents events;
    // Client errors are failures until the kill, which `stop` announces.
    std::thread uploader(
        [&] { RunUploader(*upload_stub, variants_, &next_variant_, events, ledger_); });
    std::thread trainer([&] { RunTrainer(*train_stub, 100 * round, events, ledger_); });
    AwaitKillPoint(k, events);
    events.stop = true;
    EXPECT_EQ(server_->Kill(), 128 + SIGKILL);
    uploader.join();
    trainer.join();
    server_.reset();
  }

  const std::vector<Variant> variants_ = MakeVariants();
  TempDir dir_;
  std::unique_ptr<GallopdProcess> server_;
  Ledger ledger_;
  size_t next_variant_ = 0;
};

TEST_F(CrashConsistencyTest, KillDuringIngestsAndTrainingsLosesNothingAcknowledged) {
  ASSERT_NO_FATAL_FAILURE(StartServer());
  ASSERT_NO_FATAL_FAILURE(Preload());
  std::mt19937 rng(kSeed);
  for (int round = 1; round <= kRounds; ++round) {
    const KillPoint k = DrawKillPoint(round, rng);
    SCOPED_TRACE(absl::StrCat("round ", round, ", killed ", k.ToString()));
    const size_t acknowledged_before = ledger_.acknowledged.size();
    RunAndKill(k, round);
    ASSERT_NO_FATAL_FAILURE(ExpectFileSound());
    ASSERT_NO_FATAL_FAILURE(StartServer());
    auto stub = server_->NewStub();
    ASSERT_NO_FATAL_FAILURE(ExpectAcknowledgedComplete(*stub));
    const int64_t stored = ExpectOnlyWholeUploadsStored(*stub);
    ASSERT_NO_FATAL_FAILURE(ExpectOneActiveModelLabellingAll(*stub, stored));
    std::printf(
        "[ round %2d ] killed %s: %zu uploads acknowledged this round; %lld stored, %lld of "
        "them never acknowledged; %zu trainings finished in all\n",
        round, k.ToString().c_str(), ledger_.acknowledged.size() - acknowledged_before,
        static_cast<long long>(stored),
        static_cast<long long>(stored - static_cast<int64_t>(ledger_.acknowledged.size())),
        ledger_.trained.size());
  }
  // A clean stop leaves a sound file as well.
  ASSERT_EQ(server_->Stop(), 0) << server_->Log();
  server_.reset();
  EXPECT_EQ(Column("PRAGMA integrity_check"), std::vector<std::string>{"ok"});
}

}  // namespace
}  // namespace gallop::testing
