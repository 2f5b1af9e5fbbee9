#include "server/metrics.h"

#include <algorithm>
#include <sstream>
#include <tuple>
#include <utility>

#include "prometheus/metric_family.h"
#include "prometheus/text_serializer.h"

namespace gallop::server {
namespace {

prometheus::MetricFamily GaugeFamily(std::string name, std::string help, double value) {
  prometheus::MetricFamily family;
  family.name = std::move(name);
  family.help = std::move(help);
  family.type = prometheus::MetricType::Gauge;
  prometheus::ClientMetric metric;
  metric.gauge.value = value;
  family.metric.push_back(std::move(metric));
  return family;
}

// Orders a family's series by their labels (name, value), so that every scrape lists them alike;
// prometheus-cpp keeps them in a hash map.
void SortSeries(prometheus::MetricFamily& family) {
  const auto key = [](const prometheus::ClientMetric& m) {
    std::vector<std::tuple<const std::string&, const std::string&>> labels;
    for (const prometheus::ClientMetric::Label& l : m.label) labels.emplace_back(l.name, l.value);
    return labels;
  };
  std::stable_sort(family.metric.begin(), family.metric.end(),
                   [&key](const prometheus::ClientMetric& a, const prometheus::ClientMetric& b) {
                     return key(a) < key(b);
                   });
}

}  // namespace

const std::vector<double>& ServerMetrics::DurationBuckets() {
  static const std::vector<double> buckets = {
      0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 120, 300};
  return buckets;
}

ServerMetrics::ServerMetrics(const std::string& version, double start_unix_seconds)
    : registry_(std::make_shared<prometheus::Registry>()),
      requests_(prometheus::BuildCounter()
                    .Name("gallop_rpc_requests_total")
                    .Help("gallop.v1.Motion rpcs finished, by rpc and status code")
                    .Register(*registry_)),
      durations_(prometheus::BuildHistogram()
                     .Name("gallop_rpc_duration_seconds")
                     .Help("Seconds from an rpc's start to its status, by rpc")
                     .Register(*registry_)),
      slot_wait_(prometheus::BuildHistogram()
                     .Name("gallop_compute_slot_wait_seconds")
                     .Help("Seconds a request waited for a compute slot (--threads)")
                     .Register(*registry_)
                     .Add({}, DurationBuckets())),
      ingest_stages_(prometheus::BuildHistogram()
                         .Name("gallop_ingest_stage_seconds")
                         .Help("Seconds of each stage of a stored ingest, by stage")
                         .Register(*registry_)) {
  prometheus::BuildGauge()
      .Name("gallop_build_info")
      .Help("Always 1; the label names the gallopd version")
      .Register(*registry_)
      .Add({{"version", version}})
      .Set(1);
  prometheus::BuildGauge()
      .Name("process_start_time_seconds")
      .Help("Start time of the process since the Unix epoch, in seconds")
      .Register(*registry_)
      .Add({})
      .Set(start_unix_seconds);
}

void ServerMetrics::ObserveRpc(std::string_view rpc, absl::StatusCode code, double seconds) {
  const std::string name(rpc);
  requests_.Add({{"rpc", name}, {"code", absl::StatusCodeToString(code)}}).Increment();
  durations_.Add({{"rpc", name}}, DurationBuckets()).Observe(seconds);
}

void ServerMetrics::ObserveSlotWait(double seconds) { slot_wait_.Observe(seconds); }

void ServerMetrics::ObserveIngestStage(const std::string& stage, double seconds) {
  ingest_stages_.Add({{"stage", stage}}, DurationBuckets()).Observe(seconds);
}

void ServerMetrics::SetServingGauges(std::function<ServingGauges()> source) {
  std::lock_guard<std::mutex> lock(source_mu_);
  source_ = std::move(source);
}

std::vector<prometheus::MetricFamily> ServerMetrics::Collect() const {
  std::vector<prometheus::MetricFamily> families = registry_->Collect();
  for (prometheus::MetricFamily& family : families) SortSeries(family);
  std::lock_guard<std::mutex> lock(source_mu_);
  if (!source_) return families;
  const ServingGauges now = source_();
  families.push_back(GaugeFamily("gallop_compute_slots_in_use",
                                 "Compute slots held by requests now", now.compute_slots_in_use));
  families.push_back(
      GaugeFamily("gallop_compute_slots", "Compute slots in all (--threads)", now.compute_slots));
  families.push_back(GaugeFamily("gallop_animations_stored", "Animations in the database",
                                 static_cast<double>(now.animations_stored)));
  families.push_back(GaugeFamily("gallop_model_version",
                                 "Version of the active model, 0 while none is trained",
                                 static_cast<double>(now.model_version)));
  return families;
}

std::string ServerMetrics::RenderText() const {
  std::ostringstream out;
  prometheus::TextSerializer().Serialize(out, Collect());
  return out.str();
}

}  // namespace gallop::server
