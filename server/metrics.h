// gallopd's Prometheus metrics: per-rpc request counts and latencies, compute-slot queueing,
// ingest stage times, and gauges sampled at each scrape (slots in use, animations stored, the
// active model version), plus build info and the process start time. Built on Debian's
// prometheus-cpp (core): counters and gauges are atomics, a histogram observation takes one
// short lock of that histogram. Collect() renders through prometheus::TextSerializer into the
// text exposition format 0.0.4; server/metrics_endpoint.h serves it over HTTP.
#ifndef GALLOP_SERVER_METRICS_H_
#define GALLOP_SERVER_METRICS_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "prometheus/collectable.h"
#include "prometheus/counter.h"
#include "prometheus/family.h"
#include "prometheus/gauge.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"

namespace gallop::server {

// What the scrape-time gauges read from the running service.
struct ServingGauges {
  int compute_slots_in_use = 0;
  int compute_slots = 0;
  int64_t animations_stored = 0;
  // 0 while no model is trained.
  int64_t model_version = 0;
};

class ServerMetrics final : public prometheus::Collectable {
 public:
  // `version`: gallop_build_info's label; `start_unix_seconds`: process_start_time_seconds.
  ServerMetrics(const std::string& version, double start_unix_seconds);
  ServerMetrics(const ServerMetrics&) = delete;
  ServerMetrics& operator=(const ServerMetrics&) = delete;

  // One finished rpc `rpc` (its proto name, e.g. "Ingest") with status `code` after `seconds`:
  // gallop_rpc_requests_total{rpc,code} and gallop_rpc_duration_seconds{rpc}. Thread-safe.
  void ObserveRpc(std::string_view rpc, absl::StatusCode code, double seconds);
  // Seconds a request waited for a compute slot, until it got one or gave up
  // (gallop_compute_slot_wait_seconds). Thread-safe.
  void ObserveSlotWait(double seconds);
  // One stage of a stored ingest (e.g. "decode", "store") and its seconds
  // (gallop_ingest_stage_seconds{stage}). Thread-safe.
  void ObserveIngestStage(const std::string& stage, double seconds);
  // The scrape-time gauges read `source` from now on (until then they are left out). `source`
  // is called on the scraping thread and must stay valid until it is replaced or this object
  // is destroyed. Thread-safe.
  void SetServingGauges(std::function<ServingGauges()> source);

  // Every metric family, in a stable order: the registry's, then the scrape-time gauges.
  std::vector<prometheus::MetricFamily> Collect() const override;
  // Collect() in the text exposition format; within a family the series are sorted by labels.
  std::string RenderText() const;

  // Bucket upper bounds in seconds shared by the duration histograms (+Inf is implied).
  static const std::vector<double>& DurationBuckets();

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>& requests_;
  prometheus::Family<prometheus::Histogram>& durations_;
  prometheus::Histogram& slot_wait_;
  prometheus::Family<prometheus::Histogram>& ingest_stages_;
  mutable std::mutex source_mu_;
  std::function<ServingGauges()> source_;
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_METRICS_H_
