#include "server/logging.h"

#include <grpc/support/log.h>

#include <memory>
#include <nlohmann/json.hpp>

#include "spdlog/pattern_formatter.h"
#include "spdlog/sinks/stdout_color_sinks.h"
#include "spdlog/spdlog.h"

namespace gallop::server {
namespace {

constexpr char kTextPattern[] = "%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v";
// %* is the JSON-escaped message (JsonMessageFlag).
constexpr char kJsonPattern[] =
    R"({"time":"%Y-%m-%dT%H:%M:%S.%e","level":"%l","logger":"%n","message":"%*"})";

class JsonMessageFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    const std::string escaped =
        JsonEscape(std::string_view(msg.payload.data(), msg.payload.size()));
    dest.append(escaped.data(), escaped.data() + escaped.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<JsonMessageFlag>();
  }
};

// gpr_log's callback: the line goes to the "grpc" logger at the matching level.
void LogGrpcLine(gpr_log_func_args* args) {
  const std::shared_ptr<spdlog::logger> grpc = spdlog::get("grpc");
  if (grpc == nullptr) return;
  spdlog::level::level_enum level = spdlog::level::info;
  if (args->severity == GPR_LOG_SEVERITY_DEBUG) level = spdlog::level::debug;
  if (args->severity == GPR_LOG_SEVERITY_ERROR) level = spdlog::level::err;
  grpc->log(level, "{}:{} {}", args->file != nullptr ? args->file : "?", args->line,
            args->message != nullptr ? args->message : "");
}

}  // namespace

std::string JsonEscape(std::string_view text) {
  const std::string quoted =
      nlohmann::json(std::string(text))
          .dump(-1, ' ', /*ensure_ascii=*/false, nlohmann::json::error_handler_t::replace);
  return quoted.substr(1, quoted.size() - 2);
}

void SetUpLogging(const std::string& level, const std::string& format) {
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  // Colours only in text written to a terminal; a JSON line must stay plain.
  if (format == "json") sink->set_color_mode(spdlog::color_mode::never);
  auto gallopd = std::make_shared<spdlog::logger>("gallopd", sink);
  auto grpc = std::make_shared<spdlog::logger>("grpc", sink);
  spdlog::register_logger(grpc);
  spdlog::set_default_logger(gallopd);
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  if (format == "json") {
    formatter->add_flag<JsonMessageFlag>('*').set_pattern(kJsonPattern);
  } else {
    formatter->set_pattern(kTextPattern);
  }
  spdlog::set_formatter(std::move(formatter));
  spdlog::set_level(spdlog::level::from_str(level));
  gpr_set_log_function(LogGrpcLine);
}

}  // namespace gallop::server
