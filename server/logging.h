// gallopd's log: one stream on stderr, as text for people or as JSON lines for log collectors,
// with gRPC's own log lines routed into it.
#ifndef GALLOP_SERVER_LOGGING_H_
#define GALLOP_SERVER_LOGGING_H_

#include <string>
#include <string_view>

namespace gallop::server {

// Makes the default spdlog logger "gallopd" write to stderr at `level` (trace ... off) in
// `format`: "text" (ISO time, level, message) or "json". gRPC's lines (gpr_log) go to the same sink
// as the logger "grpc", their message prefixed with the source file and line. A JSON line is
//   {"time":"2026-12-22T10:00:00.123","level":"info","logger":"gallopd","message":"..."}
// with the message escaped as a JSON string. Call once, before any other thread logs.
void SetUpLogging(const std::string& level, const std::string& format);

// `text` as the body of a JSON string (no quotes): " and \ escaped, control characters as \n,
// \t, \b, \f, \r or \u00XX, each byte sequence that is not UTF-8 replaced by U+FFFD (a path or
// client-sent name may hold any bytes; the line must stay valid JSON).
std::string JsonEscape(std::string_view text);

}  // namespace gallop::server

#endif  // GALLOP_SERVER_LOGGING_H_
