#include "server/motion_service.h"

#include <algorithm>
#include <cctype>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/analysis/strain_histograms.h"
#include "core/analysis_pipeline.h"
#include "core/histogram_channel.h"
#include "core/io/draco_frames.h"
#include "core/method.h"
#include "core/similarity/alignment.h"
#include "core/status_macros.h"
#include "server/auth_service.h"
#include "server/grpc_status.h"
#include "server/label_index.h"
#include "server/page_token.h"
#include "server/proto_convert.h"
#include "server/query_ranking.h"
#include "server/stored_analysis.h"
#include "spdlog/spdlog.h"

namespace gallop::server {
namespace {

constexpr int kDefaultTopK = 10;
constexpr int kMaxTopK = 1000;
constexpr int kDefaultPageSize = 100;
constexpr int kMaxPageSize = 1000;

double SecondsSince(absl::Time start) { return absl::ToDoubleSeconds(absl::Now() - start); }

absl::Status CheckId(const char* field, int64_t id) {
  if (id <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " is ", id, ", expected a positive animation id"));
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::Aligner> CheckAligner(v1::Aligner aligner) {
  switch (aligner) {
    case v1::ALIGNER_UNSPECIFIED:
    case v1::ALIGNER_SMITH_WATERMAN:
      return v1::ALIGNER_SMITH_WATERMAN;
    case v1::ALIGNER_DTW:
    case v1::ALIGNER_MDTW:
      return aligner;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("aligner ", static_cast<int>(aligner), " is unknown"));
  }
}

absl::StatusOr<v1::AnimationView> CheckView(v1::AnimationView view) {
  switch (view) {
    case v1::ANIMATION_VIEW_UNSPECIFIED:
    case v1::ANIMATION_VIEW_BASIC:
      return v1::ANIMATION_VIEW_BASIC;
    case v1::ANIMATION_VIEW_FULL:
      return view;
    default:
      return InvalidField("view", absl::StrCat("is ", static_cast<int>(view), ", expected 0..2"));
  }
}

// What a query header asks for besides its target.
struct QueryParameters {
  SearchOptions search;
  v1::Aligner aligner = v1::ALIGNER_SMITH_WATERMAN;
};

// The search options and aligner of `header` (INVALID_ARGUMENT for a field out of its range);
// `search_threads` threads scan the label index.
absl::StatusOr<QueryParameters> ParseQueryParameters(const v1::QueryHeader& header,
                                                     int search_threads) {
  QueryParameters query;
  SearchOptions& search = query.search;
  search.top_k = header.top_k() == 0 ? kDefaultTopK : header.top_k();
  if (search.top_k < 1 || search.top_k > kMaxTopK) {
    return absl::InvalidArgumentError(
        absl::StrCat("top_k is ", header.top_k(), ", expected 1..1000 (0 means 10)"));
  }
  if (header.has_min_rho()) {
    if (!(header.min_rho() >= 0 && header.min_rho() <= 1)) {
      return absl::InvalidArgumentError(
          absl::StrCat("min_rho is ", header.min_rho(), ", expected a number in [0, 1]"));
    }
    search.min_rho = header.min_rho();
  }
  GALLOP_ASSIGN_OR_RETURN(search.required_tags,
                          RequiredTagsFromProto("header.required_tags", header.required_tags()));
  search.threads = search_threads;
  GALLOP_ASSIGN_OR_RETURN(query.aligner, CheckAligner(header.aligner()));
  if (query.aligner != v1::ALIGNER_SMITH_WATERMAN) {
    search.min_rho.reset();  // documented as ignored by DTW/MDTW
  }
  if (header.target_case() == v1::QueryHeader::kAnimationId && header.exclude_target()) {
    search.exclude_id = header.animation_id();
  }
  return query;
}

// FAILED_PRECONDITION at once when no model can exist, so that a query is refused before its
// client sends a whole upload; OK otherwise (a model may still be training).
absl::Status FailIfNoModelCanExist(ModelManager& models, const CancelCheck& cancelled) {
  absl::StatusOr<std::shared_ptr<const ServingState>> now =
      models.AwaitModel(absl::Now(), cancelled);
  if (absl::IsFailedPrecondition(now.status())) return now.status();
  return absl::OkStatus();
}

// Whether the call `context` serves can no longer deliver a result: the client cancelled or
// went away, or its deadline passed.
bool CallOver(const grpc::ServerContext* context) {
  return context->IsCancelled() || context->deadline() <= std::chrono::system_clock::now();
}

// CANCELLED or DEADLINE_EXCEEDED naming `what` once CallOver(context); OK while it is live.
absl::Status CallEnded(const grpc::ServerContext* context, absl::string_view what) {
  if (!CallOver(context)) return absl::OkStatus();
  if (context->IsCancelled()) {
    return absl::CancelledError(absl::StrCat(what, ": the client cancelled or disconnected"));
  }
  return absl::DeadlineExceededError(absl::StrCat(what, ": the client's deadline passed"));
}

// Why an upload ended before its client half-closed: the idle watch cancelled it, or the call
// ended (see CallEnded). OK when the client half-closed.
absl::Status UploadEnded(const grpc::ServerContext* context, const IdleWatchdog::Watch& watch,
                         const UploadAssembler& upload, absl::Duration idle_timeout) {
  if (watch.timed_out()) {
    return absl::DeadlineExceededError(
        absl::StrCat("upload idle: no message for ", absl::FormatDuration(idle_timeout), " after ",
                     upload.frames_received(),
                     " frame(s), the server's limit (--upload-idle-timeout); nothing was stored"));
  }
  return CallEnded(context,
                   absl::StrCat("upload ended after ", upload.frames_received(), " frame(s)"));
}

// Reads frames until the client half-closes. Read() returns false alike for a half-close and
// for a cancellation, disconnect, deadline or idle timeout; only the first ends an upload well,
// so the call's state is checked after the last read (and again by Ingest before it commits).
template <typename Request>
absl::StatusOr<Upload> ReadFrames(grpc::ServerContext* context, grpc::ServerReader<Request>* reader,
                                  UploadAssembler& upload, IdleWatchdog::Watch& watch,
                                  absl::Duration idle_timeout) {
  Request message;
  while (reader->Read(&message)) {
    watch.Touch();
    switch (message.payload_case()) {
      case Request::kFrame:
        GALLOP_RETURN_IF_ERROR(upload.AddFrame(std::move(*message.mutable_frame())));
        break;
      case Request::kHeader:
        GALLOP_RETURN_IF_ERROR(upload.AddHeader(""));
        break;
      default:
        return upload.EmptyMessage();
    }
  }
  GALLOP_RETURN_IF_ERROR(UploadEnded(context, watch, upload, idle_timeout));
  return std::move(upload).Finish();
}

}  // namespace

// One of the server's max_concurrent_uploads places, held from admission to the end of the
// request.
class UploadPlace {
 public:
  explicit UploadPlace(std::atomic<int>* in_flight) : in_flight_(in_flight) {}
  ~UploadPlace() {
    if (held_) in_flight_->fetch_sub(1);
  }
  UploadPlace(const UploadPlace&) = delete;
  UploadPlace& operator=(const UploadPlace&) = delete;

  absl::Status Take(int limit) {
    held_ = true;
    const int before = in_flight_->fetch_add(1);
    if (before >= limit) {
      return absl::ResourceExhaustedError(
          absl::StrCat(before, " uploads are in flight, the server's limit of ", limit,
                       " (--max-concurrent-uploads); retry later"));
    }
    return absl::OkStatus();
  }

 private:
  std::atomic<int>* const in_flight_;
  bool held_ = false;
};

// One log line per request, written when the handler finishes, and the request counted in the
// service's metrics.
class MotionServiceImpl::RequestLog {
 public:
  RequestLog(const char* rpc, grpc::ServerContext* context, MotionServiceImpl& service)
      : rpc_(rpc),
        context_(context),
        metrics_(service.options_.metrics),
        start_(absl::Now()),
        caller_(CurrentCallerName()) {
    // A client-chosen id (metadata x-request-id, printable, <= 64 bytes) lets logs on both
    // sides be matched; otherwise a per-process counter.
    const auto& metadata = context->client_metadata();
    const auto it = metadata.find("x-request-id");
    if (it != metadata.end() && !it->second.empty() && it->second.size() <= 64 &&
        std::all_of(it->second.begin(), it->second.end(),
                    [](char c) { return std::isgraph(static_cast<unsigned char>(c)) != 0; })) {
      id_.assign(it->second.data(), it->second.size());
    } else {
      id_ = absl::StrCat("r", service.next_request_.fetch_add(1));
    }
  }

  // Appended to the log line ("id=12 frames=48").
  void set_detail(std::string detail) { detail_ = std::move(detail); }

  grpc::Status Finish(const absl::Status& status) {
    const absl::Duration elapsed = absl::Now() - start_;
    const double ms = absl::ToDoubleMilliseconds(elapsed);
    if (metrics_ != nullptr) {
      metrics_->ObserveRpc(rpc_, status.code(), absl::ToDoubleSeconds(elapsed));
    }
    context_->AddTrailingMetadata("x-request-id", id_);
    const std::string code = absl::StatusCodeToString(status.code());
    const std::string detail =
        absl::StrCat(" caller=", caller_, detail_.empty() ? "" : " ", detail_);
    if (status.ok()) {
      spdlog::info("{} {} {} {:.1f} ms{}", id_, rpc_, code, ms, detail);
    } else if (status.code() == absl::StatusCode::kInternal ||
               status.code() == absl::StatusCode::kDataLoss ||
               status.code() == absl::StatusCode::kUnknown) {
      spdlog::error("{} {} {} {:.1f} ms{}: {}", id_, rpc_, code, ms, detail,
                    std::string(status.message()));
    } else {
      spdlog::warn("{} {} {} {:.1f} ms{}: {}", id_, rpc_, code, ms, detail,
                   std::string(status.message()));
    }
    return ToGrpcStatus(status);
  }

 private:
  const char* rpc_;
  grpc::ServerContext* context_;
  ServerMetrics* metrics_;
  absl::Time start_;
  // The authenticated caller (server/auth_service.h), "-" without authentication.
  std::string caller_;
  std::string id_;
  std::string detail_;
};

// One Query call's stream while its target is read: the reader, the upload place, the idle
// watch and the assembler of an uploaded target.
struct MotionServiceImpl::QueryCall {
  QueryCall(grpc::ServerContext* context, grpc::ServerReader<v1::QueryRequest>* reader,
            MotionServiceImpl& service)
      : context(context),
        reader(reader),
        cancelled([context] { return context->IsCancelled(); }),
        place(&service.uploads_in_flight_),
        watch(service.idle_watchdog_.Start([context] { context->TryCancel(); })),
        upload_stream(service.options_.limits, &service.upload_budget_) {}

  grpc::ServerContext* const context;
  grpc::ServerReader<v1::QueryRequest>* const reader;
  const CancelCheck cancelled;
  // A query by stored id takes no upload place, but its stream is watched all the same.
  UploadPlace place;
  std::unique_ptr<IdleWatchdog::Watch> watch;
  UploadAssembler upload_stream;
};

// A query's target with the serving state it was resolved under and the stage timings so far.
struct MotionServiceImpl::ResolvedTarget {
  std::shared_ptr<const ServingState> state;
  QueryTarget target;
  std::vector<storage::StageTiming> timings;
};

MotionServiceImpl::MotionServiceImpl(storage::Store* store, ModelManager* models,
                                     const ServiceOptions& options)
    : store_(store),
      models_(models),
      options_(options),
      slots_(options.compute_slots),
      upload_budget_(options.max_buffered_bytes),
      idle_watchdog_(options.upload_idle_timeout),
      default_cache_(options.method.model.ged) {}

absl::Status MotionServiceImpl::AdmitUpload(grpc::ServerContext* context, UploadPlace* place,
                                            std::unique_ptr<IdleWatchdog::Watch>* watch) {
  GALLOP_RETURN_IF_ERROR(place->Take(options_.max_concurrent_uploads));
  *watch = idle_watchdog_.Start([context] { context->TryCancel(); });
  return absl::OkStatus();
}

absl::Time MotionServiceImpl::DeadlineOf(const grpc::ServerContext* context) const {
  const absl::Time deadline = absl::FromChrono(context->deadline());
  return std::min(deadline, absl::Now() + options_.max_model_wait);
}

absl::Status MotionServiceImpl::AcquireSlot(absl::Time deadline,
                                            const std::function<bool()>& cancelled,
                                            ComputeSlots::Lease* lease) {
  const absl::Time start = absl::Now();
  absl::Status acquired = slots_.Acquire(deadline, cancelled, lease);
  if (options_.metrics != nullptr) options_.metrics->ObserveSlotWait(SecondsSince(start));
  return acquired;
}

GedCache* MotionServiceImpl::DtwCache(const ServingState& state) {
  if (state.cache != nullptr) return state.cache.get();
  return &default_cache_;
}

// ---------------------------------------------------------------------------------------------
// Ingest

grpc::Status MotionServiceImpl::Ingest(grpc::ServerContext* context,
                                       grpc::ServerReader<v1::IngestRequest>* reader,
                                       v1::IngestResponse* response) {
  RequestLog log("Ingest", context, *this);
  return log.Finish(DoIngest(context, reader, response, log));
}

absl::Status MotionServiceImpl::ExistingIngestResponse(int64_t id, v1::IngestResponse* response) {
  GALLOP_ASSIGN_OR_RETURN(const storage::AnimationRecord record, store_->GetAnimation(id));
  GALLOP_ASSIGN_OR_RETURN(const storage::AnalysisRecord analysis, store_->GetAnalysis(id));
  response->Clear();
  response->set_animation_id(id);
  response->set_already_existed(true);
  response->set_content_hash(record.content_hash);
  SummaryToProto(record, &analysis, response->mutable_summary());
  TimingsToProto(analysis.timings, response->mutable_timings());
  const std::shared_ptr<const ServingState> state = models_->state();
  response->set_model_version(state->index->Find(id).has_value() ? state->version : 0);
  return absl::OkStatus();
}

absl::Status MotionServiceImpl::DoIngest(grpc::ServerContext* context,
                                         grpc::ServerReader<v1::IngestRequest>* reader,
                                         v1::IngestResponse* response, RequestLog& log) {
  UploadPlace place(&uploads_in_flight_);
  std::unique_ptr<IdleWatchdog::Watch> watch;
  GALLOP_RETURN_IF_ERROR(AdmitUpload(context, &place, &watch));
  UploadAssembler upload_stream(options_.limits, &upload_budget_);
  v1::IngestRequest first;
  if (!reader->Read(&first)) {
    GALLOP_RETURN_IF_ERROR(
        UploadEnded(context, *watch, upload_stream, options_.upload_idle_timeout));
    return std::move(upload_stream).Finish().status();
  }
  watch->Touch();
  const absl::Time receive_start = absl::Now();
  if (first.payload_case() == v1::IngestRequest::kFrame) {
    return upload_stream.AddFrame(std::move(*first.mutable_frame()));
  }
  if (first.payload_case() != v1::IngestRequest::kHeader) return upload_stream.EmptyMessage();
  GALLOP_ASSIGN_OR_RETURN(
      const UploadHeader header,
      UploadHeaderFromProto(first.header(), /*require_name=*/true, options_.method.analysis));
  const std::string source = absl::StrCat("upload '", header.name, "'");
  GALLOP_RETURN_IF_ERROR(upload_stream.AddHeader(source));
  reader->SendInitialMetadata();  // the header is accepted (see the rpc's contract)
  GALLOP_ASSIGN_OR_RETURN(Upload upload, ReadFrames(context, reader, upload_stream, *watch,
                                                    options_.upload_idle_timeout));
  watch.reset();  // the client waits for the analysis now
  const double receive_ms = absl::ToDoubleMilliseconds(absl::Now() - receive_start);
  log.set_detail(absl::StrCat("frames=", upload.frames.size(), " bytes=", upload.bytes));

  // Idempotency: the same frames again are answered from the database without analysing.
  GALLOP_ASSIGN_OR_RETURN(const std::optional<int64_t> existing,
                          store_->FindByContentHash(upload.content_hash));
  if (existing.has_value()) {
    log.set_detail(absl::StrCat("id=", *existing, " already_existed"));
    return ExistingIngestResponse(*existing, response);
  }

  ComputeSlots::Lease lease;
  GALLOP_RETURN_IF_ERROR(AcquireSlot(
      DeadlineOf(context), [context] { return context->IsCancelled(); }, &lease));
  GALLOP_ASSIGN_OR_RETURN(AnalysedFrames analysed,
                          AnalyseDecoded(*upload.mesh, header.options, upload.decode_seconds));
  upload.mesh.reset();  // the positions are not needed past the analysis
  Analysis& analysis = analysed.analysis;
  v1::AnalysisSummary summary;
  SummaryToProto(analysis, &summary);

  storage::NewAnimation animation;
  animation.name = header.name;
  animation.tags = header.tags;
  animation.frame_rate = header.frame_rate;
  animation.num_vertices = analysis.vertices;
  animation.num_triangles = analysis.triangles;
  animation.frames = std::move(upload.frames);
  animation.content_hash = upload.content_hash;
  animation.analysis = TakeAnalysisRecord(&analysed, header.options, options_.method);
  animation.evolving_graph = std::move(analysis.graph);
  // The analysis took a while: a client that left meanwhile gets nothing stored. The store
  // checks once more inside the transaction, right before it commits.
  GALLOP_RETURN_IF_ERROR(CallEnded(context, "ingest"));
  animation.abandoned = [context] { return CallOver(context); };
  GALLOP_ASSIGN_OR_RETURN(const CommitResult commit,
                          models_->CommitAnimation(std::move(animation)));
  if (commit.inserted.already_existed) {
    // A concurrent upload of the same frames committed first.
    log.set_detail(absl::StrCat("id=", commit.inserted.id, " already_existed"));
    return ExistingIngestResponse(commit.inserted.id, response);
  }
  std::vector<storage::StageTiming> timings = std::move(analysed.timings);
  if (commit.model_version != 0) timings.push_back({"labelling", commit.labelling_seconds});
  timings.push_back({"store", commit.store_seconds});
  if (options_.metrics != nullptr) {
    for (const storage::StageTiming& timing : timings) {
      options_.metrics->ObserveIngestStage(timing.stage, timing.seconds);
    }
  }
  response->set_animation_id(commit.inserted.id);
  response->set_already_existed(false);
  response->set_content_hash(upload.content_hash);
  *response->mutable_summary() = summary;
  TimingsToProto(timings, response->mutable_timings());
  response->set_model_version(commit.model_version);
  log.set_detail(
      absl::StrFormat("id=%d frames=%d triangles=%d key_frames=%d model=%d receive=%.1fms",
                      commit.inserted.id, summary.frames(), summary.triangles(),
                      summary.key_frames(), commit.model_version, receive_ms));
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// Query

grpc::Status MotionServiceImpl::Query(grpc::ServerContext* context,
                                      grpc::ServerReader<v1::QueryRequest>* reader,
                                      v1::QueryResponse* response) {
  RequestLog log("Query", context, *this);
  return log.Finish(DoQuery(context, reader, response, log));
}

absl::Status MotionServiceImpl::DoQuery(grpc::ServerContext* context,
                                        grpc::ServerReader<v1::QueryRequest>* reader,
                                        v1::QueryResponse* response, RequestLog& log) {
  QueryCall call(context, reader, *this);
  GALLOP_ASSIGN_OR_RETURN(const v1::QueryHeader header, ReadQueryHeader(call));
  GALLOP_ASSIGN_OR_RETURN(const QueryParameters query,
                          ParseQueryParameters(header, options_.search_threads));
  GALLOP_RETURN_IF_ERROR(FailIfNoModelCanExist(*models_, call.cancelled));
  const bool sw = query.aligner == v1::ALIGNER_SMITH_WATERMAN;
  GALLOP_ASSIGN_OR_RETURN(ResolvedTarget resolved, ResolveTarget(header, sw, call, log, response));
  const ServingState& state = *resolved.state;
  response->set_aligner(query.aligner);
  const absl::Time rank_start = absl::Now();
  if (sw) {
    SearchOptions search = query.search;
    search.model = state.model.get();
    RankBySmithWaterman(resolved.target, *state.index, state.model->scoring(), state.version,
                        search, options_.method.histogram_weight, response);
    resolved.timings.push_back({"search", SecondsSince(rank_start)});
  } else {
    const DtwRankingOptions dtw{.mdtw = query.aligner == v1::ALIGNER_MDTW,
                                .cache = DtwCache(state),
                                .max_cells = options_.max_dtw_cells};
    GALLOP_RETURN_IF_ERROR(RankByDtw(resolved.target, *state.index, query.search, dtw, *store_,
                                     call.cancelled, response));
    resolved.timings.push_back({"dtw", SecondsSince(rank_start)});
  }
  TimingsToProto(resolved.timings, response->mutable_timings());
  return absl::OkStatus();
}

absl::StatusOr<v1::QueryHeader> MotionServiceImpl::ReadQueryHeader(QueryCall& call) {
  v1::QueryRequest first;
  if (!call.reader->Read(&first)) {
    GALLOP_RETURN_IF_ERROR(
        UploadEnded(call.context, *call.watch, call.upload_stream, options_.upload_idle_timeout));
    return std::move(call.upload_stream).Finish().status();
  }
  call.watch->Touch();
  if (first.payload_case() == v1::QueryRequest::kFrame) {
    return call.upload_stream.AddFrame(std::move(*first.mutable_frame()));
  }
  if (first.payload_case() != v1::QueryRequest::kHeader) return call.upload_stream.EmptyMessage();
  return std::move(*first.mutable_header());
}

absl::StatusOr<MotionServiceImpl::ResolvedTarget> MotionServiceImpl::ResolveTarget(
    const v1::QueryHeader& header, bool sw, QueryCall& call, RequestLog& log,
    v1::QueryResponse* response) {
  switch (header.target_case()) {
    case v1::QueryHeader::kAnimationId:
      return ResolveStoredTarget(header.animation_id(), sw, call, log);
    case v1::QueryHeader::kUpload:
      return ResolveUploadedTarget(header.upload(), sw, call, log, response);
    default:
      return absl::InvalidArgumentError(
          "header.target is not set: give a stored animation_id or an upload");
  }
}

absl::StatusOr<MotionServiceImpl::ResolvedTarget> MotionServiceImpl::ResolveStoredTarget(
    int64_t id, bool sw, QueryCall& call, RequestLog& log) {
  GALLOP_RETURN_IF_ERROR(CheckId("header.animation_id", id));
  v1::QueryRequest extra;
  if (call.reader->Read(&extra)) {
    return absl::InvalidArgumentError(
        "header missing or out of order: message 1 follows a query by stored id; frames "
        "follow only when the target is an upload");
  }
  GALLOP_RETURN_IF_ERROR(
      UploadEnded(call.context, *call.watch, call.upload_stream, options_.upload_idle_timeout));
  call.watch.reset();
  log.set_detail(absl::StrCat("target=", id));
  ResolvedTarget resolved;
  GALLOP_ASSIGN_OR_RETURN(resolved.state,
                          models_->AwaitModel(DeadlineOf(call.context), call.cancelled));
  std::optional<size_t> row = resolved.state->index->Find(id);
  if (!row.has_value()) {
    // Unknown, or committed after the snapshot was taken: look again once.
    GALLOP_RETURN_IF_ERROR(store_->GetAnimation(id).status());
    resolved.state = models_->state();
    row = resolved.state->index->Find(id);
    if (!row.has_value()) {
      return absl::UnavailableError(
          absl::StrCat("animation ", id, " is not labelled yet; retry shortly"));
    }
  }
  const LabelIndex& index = *resolved.state->index;
  QueryTarget& target = resolved.target;
  target.labels = index.LabelsAsInts(*row);
  target.self_score = index.self_score(*row);
  target.frames = index.key_frames(*row);
  target.histograms = index.histograms(*row);
  target.frame_rate = index.frame_rate(*row);
  if (!sw) {
    GALLOP_ASSIGN_OR_RETURN(target.graph, store_->GetEvolvingGraph(id, storage::Detail::kSummary));
  }
  return resolved;
}

absl::StatusOr<MotionServiceImpl::ResolvedTarget> MotionServiceImpl::ResolveUploadedTarget(
    const v1::AnimationHeader& header, bool sw, QueryCall& call, RequestLog& log,
    v1::QueryResponse* response) {
  GALLOP_ASSIGN_OR_RETURN(
      const UploadHeader upload_header,
      UploadHeaderFromProto(header, /*require_name=*/false, options_.method.analysis));
  GALLOP_RETURN_IF_ERROR(call.place.Take(options_.max_concurrent_uploads));
  GALLOP_RETURN_IF_ERROR(call.upload_stream.AddHeader("query upload"));
  GALLOP_ASSIGN_OR_RETURN(const Upload upload,
                          ReadFrames(call.context, call.reader, call.upload_stream, *call.watch,
                                     options_.upload_idle_timeout));
  call.watch.reset();  // the client waits for the analysis now
  log.set_detail(absl::StrCat("target=upload frames=", upload.frames.size()));
  absl::StatusOr<AnalysedFrames> analysed;
  {
    // The slot covers the analysis only, not the wait for a first model below.
    ComputeSlots::Lease lease;
    GALLOP_RETURN_IF_ERROR(AcquireSlot(DeadlineOf(call.context), call.cancelled, &lease));
    analysed = AnalyseDecoded(*upload.mesh, upload_header.options, upload.decode_seconds);
  }
  GALLOP_RETURN_IF_ERROR(analysed.status());
  ResolvedTarget resolved;
  resolved.timings = std::move(analysed->timings);
  SummaryToProto(analysed->analysis, response->mutable_target_summary());
  GALLOP_ASSIGN_OR_RETURN(resolved.state,
                          models_->AwaitModel(DeadlineOf(call.context), call.cancelled));
  QueryTarget& target = resolved.target;
  target.graph = std::move(analysed->analysis.graph);
  target.frames = KeyFrameRanges(target.graph);
  target.histograms = std::move(analysed->analysis.histograms);
  target.frame_rate = upload_header.options.frame_rate;
  if (sw) {
    const absl::Time start = absl::Now();
    const ServingState& state = *resolved.state;
    const SequenceLabels labels =
        LabelKeyFrames(*state.model, models_->LabellingCache(state), target.graph.key_frames);
    target.labels.assign(labels.labels.begin(), labels.labels.end());
    target.self_score = labels.self_score;
    resolved.timings.push_back({"labelling", SecondsSince(start)});
  }
  return resolved;
}

// ---------------------------------------------------------------------------------------------
// Compare

grpc::Status MotionServiceImpl::Compare(grpc::ServerContext* context,
                                        const v1::CompareRequest* request,
                                        v1::CompareResponse* response) {
  RequestLog log("Compare", context, *this);
  log.set_detail(absl::StrCat("first=", request->first_id(), " second=", request->second_id()));
  return log.Finish(DoCompare(context, *request, response));
}

absl::Status MotionServiceImpl::DoCompare(grpc::ServerContext* context,
                                          const v1::CompareRequest& request,
                                          v1::CompareResponse* response) {
  GALLOP_RETURN_IF_ERROR(CheckId("first_id", request.first_id()));
  GALLOP_RETURN_IF_ERROR(CheckId("second_id", request.second_id()));
  GALLOP_ASSIGN_OR_RETURN(const v1::Aligner aligner, CheckAligner(request.aligner()));
  response->set_aligner(aligner);
  if (aligner != v1::ALIGNER_SMITH_WATERMAN) {
    GALLOP_ASSIGN_OR_RETURN(
        const EvolvingGraph a,
        store_->GetEvolvingGraph(request.first_id(), storage::Detail::kSummary));
    GALLOP_ASSIGN_OR_RETURN(
        const EvolvingGraph b,
        store_->GetEvolvingGraph(request.second_id(), storage::Detail::kSummary));
    const std::shared_ptr<const ServingState> state = models_->state();
    GALLOP_ASSIGN_OR_RETURN(
        const DtwAlignment aligned,
        AlignByDtw(a, b, aligner == v1::ALIGNER_MDTW, DtwCache(*state), options_.max_dtw_cells));
    response->set_distance(aligned.distance);
    MatchesToProto(aligned.key_frame_pairs, KeyFrameRanges(a), KeyFrameRanges(b),
                   response->mutable_matches());
    response->set_model_version(0);
    return absl::OkStatus();
  }
  // Unknown ids are NOT_FOUND even before a model exists.
  GALLOP_RETURN_IF_ERROR(store_->GetAnimation(request.first_id()).status());
  GALLOP_RETURN_IF_ERROR(store_->GetAnimation(request.second_id()).status());
  GALLOP_ASSIGN_OR_RETURN(
      const std::shared_ptr<const ServingState> state,
      models_->AwaitModel(DeadlineOf(context), [context] { return context->IsCancelled(); }));
  const LabelIndex& index = *state->index;
  const std::optional<size_t> a = index.Find(request.first_id());
  const std::optional<size_t> b = index.Find(request.second_id());
  if (!a.has_value() || !b.has_value()) {
    return absl::UnavailableError("an animation of the pair is not labelled yet; retry shortly");
  }
  const Similarity s =
      ComputeSimilarity(index.LabelsAsInts(*a), index.LabelsAsInts(*b), state->model->scoring());
  response->set_rho(s.rho);
  response->set_delta_ab(s.delta_ab);
  response->set_delta_aa(s.delta_aa);
  response->set_delta_bb(s.delta_bb);
  response->set_score(s.rho);
  if (options_.method.histogram_weight > 0) {
    const double affinity =
        HistogramChannelAffinity(index.histograms(*a), index.frame_rate(*a), index.histograms(*b),
                                 index.frame_rate(*b), state->model.get());
    response->set_histogram_affinity(affinity);
    response->set_score(MotionScore(options_.method, s.rho, affinity));
  }
  MatchesToProto(s.alignment.pairs, index.key_frames(*a), index.key_frames(*b),
                 response->mutable_matches());
  response->set_model_version(state->version);
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// Animations

grpc::Status MotionServiceImpl::GetAnimation(grpc::ServerContext* context,
                                             const v1::GetAnimationRequest* request,
                                             v1::Animation* response) {
  RequestLog log("GetAnimation", context, *this);
  log.set_detail(absl::StrCat("id=", request->id()));
  const auto run = [&]() -> absl::Status {
    GALLOP_RETURN_IF_ERROR(CheckId("id", request->id()));
    GALLOP_ASSIGN_OR_RETURN(const storage::AnimationRecord record,
                            store_->GetAnimation(request->id()));
    GALLOP_ASSIGN_OR_RETURN(const storage::AnalysisRecord analysis,
                            store_->GetAnalysis(request->id()));
    AnimationToProto(record, &analysis, response);
    return absl::OkStatus();
  };
  return log.Finish(run());
}

grpc::Status MotionServiceImpl::ListAnimations(grpc::ServerContext* context,
                                               const v1::ListAnimationsRequest* request,
                                               v1::ListAnimationsResponse* response) {
  RequestLog log("ListAnimations", context, *this);
  const auto run = [&]() -> absl::Status {
    if (request->page_size() < 0) {
      return InvalidField("page_size",
                          absl::StrCat("is ", request->page_size(), ", expected 0..1000"));
    }
    GALLOP_ASSIGN_OR_RETURN(const v1::AnimationView view, CheckView(request->view()));
    storage::ListRequest list;
    list.page_size =
        request->page_size() == 0 ? kDefaultPageSize : std::min(request->page_size(), kMaxPageSize);
    GALLOP_ASSIGN_OR_RETURN(list.required_tags,
                            RequiredTagsFromProto("required_tags", request->required_tags()));
    GALLOP_ASSIGN_OR_RETURN(list.after_id,
                            AfterIdFromPageToken(request->page_token(), list.required_tags));
    GALLOP_ASSIGN_OR_RETURN(const storage::AnimationPage page, store_->ListAnimations(list));
    GALLOP_ASSIGN_OR_RETURN(const int64_t total, store_->CountAnimations());
    for (const storage::AnimationRecord& record : page.animations) {
      // BASIC carries the counts of the animation rows only: the rest of the summary needs a
      // decode of each analysis, which FULL pays for.
      std::optional<storage::AnalysisRecord> analysis;
      if (view == v1::ANIMATION_VIEW_FULL) {
        absl::StatusOr<storage::AnalysisRecord> read = store_->GetAnalysis(record.id);
        if (absl::IsNotFound(read.status())) continue;  // deleted since the page was read
        GALLOP_RETURN_IF_ERROR(read.status());
        analysis = *std::move(read);
      }
      AnimationToProto(record, analysis ? &*analysis : nullptr, response->add_animations());
    }
    if (page.next_after_id != 0) {
      response->set_next_page_token(PageTokenFor(page.next_after_id, list.required_tags));
    }
    response->set_total_count(total);
    log.set_detail(absl::StrCat("returned=", response->animations_size(),
                                " view=", v1::AnimationView_Name(view)));
    return absl::OkStatus();
  };
  return log.Finish(run());
}

grpc::Status MotionServiceImpl::UpdateAnimation(grpc::ServerContext* context,
                                                const v1::UpdateAnimationRequest* request,
                                                v1::Animation* response) {
  RequestLog log("UpdateAnimation", context, *this);
  log.set_detail(absl::StrCat("id=", request->animation().id(),
                              " mask=", absl::StrJoin(request->update_mask().paths(), ",")));
  const auto run = [&]() -> absl::Status {
    GALLOP_ASSIGN_OR_RETURN(const UpdateAnimationCall call, UpdateFromProto(*request));
    GALLOP_ASSIGN_OR_RETURN(const storage::AnimationRecord record,
                            models_->UpdateAnimation(call.id, call.update));
    GALLOP_ASSIGN_OR_RETURN(const storage::AnalysisRecord analysis, store_->GetAnalysis(call.id));
    AnimationToProto(record, &analysis, response);
    return absl::OkStatus();
  };
  return log.Finish(run());
}

grpc::Status MotionServiceImpl::DeleteAnimation(grpc::ServerContext* context,
                                                const v1::DeleteAnimationRequest* request,
                                                v1::DeleteAnimationResponse*) {
  RequestLog log("DeleteAnimation", context, *this);
  log.set_detail(absl::StrCat("id=", request->id()));
  const auto run = [&]() -> absl::Status {
    GALLOP_RETURN_IF_ERROR(CheckId("id", request->id()));
    return models_->DeleteAnimation(request->id());
  };
  return log.Finish(run());
}

grpc::Status MotionServiceImpl::GetAnalysis(grpc::ServerContext* context,
                                            const v1::GetAnalysisRequest* request,
                                            v1::Analysis* response) {
  RequestLog log("GetAnalysis", context, *this);
  log.set_detail(absl::StrCat("id=", request->id()));
  const auto run = [&]() -> absl::Status {
    const int64_t id = request->id();
    GALLOP_RETURN_IF_ERROR(CheckId("id", id));
    GALLOP_ASSIGN_OR_RETURN(const storage::AnimationRecord record, store_->GetAnimation(id));
    GALLOP_ASSIGN_OR_RETURN(const storage::AnalysisRecord analysis, store_->GetAnalysis(id));
    GALLOP_ASSIGN_OR_RETURN(const EvolvingGraph graph,
                            store_->GetEvolvingGraph(id, request->include_node_of_triangle()
                                                             ? storage::Detail::kFull
                                                             : storage::Detail::kSummary));
    const std::shared_ptr<const ServingState> state = models_->state();
    const std::optional<size_t> row = state->index->Find(id);
    const absl::Span<const uint8_t> labels =
        row.has_value() ? state->index->labels(*row) : absl::Span<const uint8_t>();
    AnalysisToProto(record, analysis, graph, labels, state->version, request->include_footprints(),
                    request->include_node_of_triangle(), response);
    return absl::OkStatus();
  };
  return log.Finish(run());
}

grpc::Status MotionServiceImpl::ExportAnimation(
    grpc::ServerContext* context, const v1::ExportAnimationRequest* request,
    grpc::ServerWriter<v1::ExportAnimationResponse>* writer) {
  RequestLog log("ExportAnimation", context, *this);
  log.set_detail(absl::StrCat("id=", request->id()));
  return log.Finish(DoExport(context, *request, writer));
}

absl::Status MotionServiceImpl::DoExport(grpc::ServerContext* context,
                                         const v1::ExportAnimationRequest& request,
                                         grpc::ServerWriter<v1::ExportAnimationResponse>* writer) {
  GALLOP_RETURN_IF_ERROR(CheckId("id", request.id()));
  GALLOP_ASSIGN_OR_RETURN(const storage::AnimationRecord record,
                          store_->GetAnimation(request.id()));
  GALLOP_ASSIGN_OR_RETURN(const storage::AnalysisRecord analysis,
                          store_->GetAnalysis(request.id()));
  v1::ExportAnimationResponse message;
  AnimationToProto(record, &analysis, message.mutable_animation());
  if (!writer->Write(message)) return absl::CancelledError("the client went away");
  // One frame in memory at a time, however long the animation.
  for (int p = 0; p < record.num_frames; ++p) {
    if (context->IsCancelled()) return absl::CancelledError("export cancelled");
    GALLOP_ASSIGN_OR_RETURN(*message.mutable_frame(), store_->GetFrame(request.id(), p));
    if (!writer->Write(message)) return absl::CancelledError("the client went away");
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// Model

grpc::Status MotionServiceImpl::TrainModel(grpc::ServerContext* context,
                                           const v1::TrainModelRequest* request,
                                           grpc::ServerWriter<v1::TrainModelProgress>* writer) {
  RequestLog log("TrainModel", context, *this);
  return log.Finish(DoTrain(context, *request, writer, log));
}

absl::Status MotionServiceImpl::DoTrain(grpc::ServerContext* context,
                                        const v1::TrainModelRequest& request,
                                        grpc::ServerWriter<v1::TrainModelProgress>* writer,
                                        RequestLog& log) {
  GALLOP_ASSIGN_OR_RETURN(const TrainParams params,
                          TrainParamsFromProto(request, models_->default_params()));
  bool client_gone = false;
  const ProgressSink sink = [&](const TrainProgress& progress) {
    // STAGE_DONE goes out below, with the model.
    if (progress.stage == TrainStage::kDone || client_gone) return;
    v1::TrainModelProgress message;
    message.set_stage(StageToProto(progress.stage));
    message.set_fraction(progress.fraction);
    message.set_message(progress.message);
    if (!writer->Write(message)) client_gone = true;
  };
  const CancelCheck cancelled = [&] { return client_gone || context->IsCancelled(); };
  GALLOP_ASSIGN_OR_RETURN(const ModelInfo info, models_->Train(params, sink, cancelled));
  v1::TrainModelProgress done;
  done.set_stage(v1::TrainModelProgress::STAGE_DONE);
  done.set_fraction(1);
  done.set_message(absl::StrCat("model version ", info.version, " is active"));
  ModelToProto(info, models_->corpus_size(), done.mutable_model());
  writer->Write(done);
  log.set_detail(absl::StrCat("version=", info.version, " animations=", info.trained_on_animations,
                              " graphs=", info.trained_on_graphs, " K=", info.num_clusters));
  return absl::OkStatus();
}

grpc::Status MotionServiceImpl::GetModel(grpc::ServerContext* context, const v1::GetModelRequest*,
                                         v1::Model* response) {
  RequestLog log("GetModel", context, *this);
  const std::shared_ptr<const ServingState> state = models_->state();
  if (state->model == nullptr) {
    return log.Finish(absl::NotFoundError(absl::StrCat(
        "no model has been trained yet (", models_->corpus_size(), " stored animations)")));
  }
  ModelToProto(state->info, models_->corpus_size(), response);
  log.set_detail(absl::StrCat("version=", state->version));
  return log.Finish(absl::OkStatus());
}

}  // namespace gallop::server
