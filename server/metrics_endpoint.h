// The HTTP listener of --metrics-listen: GET /metrics answers ServerMetrics in the Prometheus
// text exposition format; any other path is 404. Served by prometheus-cpp's Exposer (civetweb,
// two threads), plain HTTP without authentication, which is why gallopd only binds it to a
// non-loopback address with --metrics-allow-remote (CheckMetricsExposure).
#ifndef GALLOP_SERVER_METRICS_ENDPOINT_H_
#define GALLOP_SERVER_METRICS_ENDPOINT_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "server/metrics.h"

namespace prometheus {
class Exposer;
}  // namespace prometheus

namespace gallop::server {

class MetricsEndpoint {
 public:
  // Listens on `address` (host:port; port 0 picks a free one) and serves `metrics`, which must
  // outlive the endpoint. UNAVAILABLE naming the address when it cannot listen.
  static absl::StatusOr<std::unique_ptr<MetricsEndpoint>> Start(
      const std::string& address, const std::shared_ptr<ServerMetrics>& metrics);
  ~MetricsEndpoint();
  MetricsEndpoint(const MetricsEndpoint&) = delete;
  MetricsEndpoint& operator=(const MetricsEndpoint&) = delete;

  // The port bound.
  int port() const { return port_; }

 private:
  MetricsEndpoint() = default;
  std::unique_ptr<prometheus::Exposer> exposer_;
  int port_ = 0;
};

}  // namespace gallop::server

#endif  // GALLOP_SERVER_METRICS_ENDPOINT_H_
