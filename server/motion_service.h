// The gallop.v1.Motion service: short handlers that turn requests into core and storage calls
// and the results back into messages (server/proto_convert.h), in the shape of gRPC's
// route_guide example. Each handler logs one line (request id, rpc, status code, milliseconds,
// the error message for failures) and ends with ToGrpcStatus(). Model state, the label index
// and training live in ModelManager; the handlers only read its snapshots. Query ranks in
// server/query_ranking.h.
#ifndef GALLOP_SERVER_MOTION_SERVICE_H_
#define GALLOP_SERVER_MOTION_SERVICE_H_

#include <atomic>
#include <cstdint>
#include <memory>

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "core/method.h"
#include "core/similarity/graph_edit_distance.h"
#include "gallop/v1/gallop.grpc.pb.h"
#include "server/compute_slots.h"
#include "server/idle_watchdog.h"
#include "server/ingest_stream.h"
#include "server/metrics.h"
#include "server/model_manager.h"
#include "server/upload_budget.h"
#include "storage/store.h"

namespace gallop::server {

struct ServiceOptions {
  UploadLimits limits;
  // The analysis options uploads start from (a header overrides its fields), and the edit
  // distance options of DTW/mDTW before a model exists: the server's method preset.
  MethodOptions method = DefaultMethod();
  // Requests decoding and analysing uploads at once (--threads), >= 1.
  int compute_slots = 2;
  // Threads of one query's label scan on large corpora, >= 1.
  int search_threads = 2;
  // How long a request without a deadline waits for the first model to finish training.
  absl::Duration max_model_wait = absl::Minutes(10);
  // DTW/mDTW compare frame by frame; larger frame matrices are refused (RESOURCE_EXHAUSTED).
  int64_t max_dtw_cells = int64_t{1} << 24;
  // Ingest and Query uploads in flight at once (--max-concurrent-uploads), >= 1; one more is
  // RESOURCE_EXHAUSTED at once.
  int max_concurrent_uploads = 32;
  // Bytes all uploads in flight may hold together, frames as received plus decoded positions
  // (--max-buffered-bytes), >= 1.
  int64_t max_buffered_bytes = int64_t{2} << 30;
  // An upload whose client sends no message for this long is cancelled and stores nothing
  // (--upload-idle-timeout), > 0.
  absl::Duration upload_idle_timeout = absl::Seconds(30);
  // Where rpcs, compute-slot waits and ingest stage times are counted (--metrics-listen); null
  // counts nothing. Must outlive the service.
  ServerMetrics* metrics = nullptr;
};

class MotionServiceImpl final : public v1::Motion::Service {
 public:
  // `store` and `models` must outlive the service.
  MotionServiceImpl(storage::Store* store, ModelManager* models, const ServiceOptions& options);

  grpc::Status Ingest(grpc::ServerContext* context, grpc::ServerReader<v1::IngestRequest>* reader,
                      v1::IngestResponse* response) override;
  grpc::Status Query(grpc::ServerContext* context, grpc::ServerReader<v1::QueryRequest>* reader,
                     v1::QueryResponse* response) override;
  grpc::Status Compare(grpc::ServerContext* context, const v1::CompareRequest* request,
                       v1::CompareResponse* response) override;
  grpc::Status GetAnimation(grpc::ServerContext* context, const v1::GetAnimationRequest* request,
                            v1::Animation* response) override;
  grpc::Status ListAnimations(grpc::ServerContext* context,
                              const v1::ListAnimationsRequest* request,
                              v1::ListAnimationsResponse* response) override;
  grpc::Status DeleteAnimation(grpc::ServerContext* context,
                               const v1::DeleteAnimationRequest* request,
                               v1::DeleteAnimationResponse* response) override;
  grpc::Status UpdateAnimation(grpc::ServerContext* context,
                               const v1::UpdateAnimationRequest* request,
                               v1::Animation* response) override;
  grpc::Status GetAnalysis(grpc::ServerContext* context, const v1::GetAnalysisRequest* request,
                           v1::Analysis* response) override;
  grpc::Status ExportAnimation(grpc::ServerContext* context,
                               const v1::ExportAnimationRequest* request,
                               grpc::ServerWriter<v1::ExportAnimationResponse>* writer) override;
  grpc::Status TrainModel(grpc::ServerContext* context, const v1::TrainModelRequest* request,
                          grpc::ServerWriter<v1::TrainModelProgress>* writer) override;
  grpc::Status GetModel(grpc::ServerContext* context, const v1::GetModelRequest* request,
                        v1::Model* response) override;

  // Compute slots held by requests now, and in all (for the metrics' gauges).
  int compute_slots_in_use() const { return slots_.in_use(); }
  int compute_slots() const { return slots_.slots(); }

 private:
  class RequestLog;

  absl::Status DoIngest(grpc::ServerContext* context, grpc::ServerReader<v1::IngestRequest>* reader,
                        v1::IngestResponse* response, RequestLog& log);
  absl::Status DoQuery(grpc::ServerContext* context, grpc::ServerReader<v1::QueryRequest>* reader,
                       v1::QueryResponse* response, RequestLog& log);
  // The steps of DoQuery: parse the header (ParseQueryParameters), resolve the target, rank
  // (server/query_ranking.h).
  struct QueryCall;
  struct ResolvedTarget;
  // The first message's header; the first message must be one (INVALID_ARGUMENT otherwise), or
  // the stream's end explains why there is none.
  absl::StatusOr<v1::QueryHeader> ReadQueryHeader(QueryCall& call);
  // The target of `header` by stored id or by upload; INVALID_ARGUMENT when it has none. `sw`:
  // the query aligns by Smith-Waterman, which needs the target's labels (DTW/mDTW need its graph).
  absl::StatusOr<ResolvedTarget> ResolveTarget(const v1::QueryHeader& header, bool sw,
                                               QueryCall& call, RequestLog& log,
                                               v1::QueryResponse* response);
  // A stored animation as the target: its labels, frames and histograms from the label index
  // (its graph from the store for DTW/mDTW when !sw). Ends the stream, which must hold nothing
  // more, and waits for a model.
  absl::StatusOr<ResolvedTarget> ResolveStoredTarget(int64_t id, bool sw, QueryCall& call,
                                                     RequestLog& log);
  // An upload as the target: takes an upload place, reads the frames, analyses them in a
  // compute slot (its summary into `response`), waits for a model and, when sw, labels its key
  // frames.
  absl::StatusOr<ResolvedTarget> ResolveUploadedTarget(const v1::AnimationHeader& header, bool sw,
                                                       QueryCall& call, RequestLog& log,
                                                       v1::QueryResponse* response);
  absl::Status DoCompare(grpc::ServerContext* context, const v1::CompareRequest& request,
                         v1::CompareResponse* response);
  absl::Status DoExport(grpc::ServerContext* context, const v1::ExportAnimationRequest& request,
                        grpc::ServerWriter<v1::ExportAnimationResponse>* writer);
  absl::Status DoTrain(grpc::ServerContext* context, const v1::TrainModelRequest& request,
                       grpc::ServerWriter<v1::TrainModelProgress>* writer, RequestLog& log);
  // Fills an IngestResponse from the stored animation `id` (already_existed = true).
  absl::Status ExistingIngestResponse(int64_t id, v1::IngestResponse* response);
  // The cache DTW/mDTW use: the model's when one exists, else the service's own.
  GedCache* DtwCache(const ServingState& state);
  absl::Time DeadlineOf(const grpc::ServerContext* context) const;
  // slots_.Acquire(), its wait counted in the metrics.
  absl::Status AcquireSlot(absl::Time deadline, const std::function<bool()>& cancelled,
                           ComputeSlots::Lease* lease);
  // Takes one of the max_concurrent_uploads places into `place` (RESOURCE_EXHAUSTED when none
  // is free) and starts the idle watch of the upload `context` serves.
  absl::Status AdmitUpload(grpc::ServerContext* context, class UploadPlace* place,
                           std::unique_ptr<IdleWatchdog::Watch>* watch);

  storage::Store* const store_;
  ModelManager* const models_;
  const ServiceOptions options_;
  ComputeSlots slots_;
  UploadBudget upload_budget_;
  IdleWatchdog idle_watchdog_;
  std::atomic<int> uploads_in_flight_{0};
  // Edit distances of the method's options for DTW before any model exists.
  GedCache default_cache_;
  std::atomic<uint64_t> next_request_{1};
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_MOTION_SERVICE_H_
