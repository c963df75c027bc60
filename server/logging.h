#pragma once
// spdlog set-up for graspd: one stderr sink, text or JSON lines.
//   text: 2024-01-01 12:00:00.123 [info] graspd listening on 127.0.0.1:50051
//   json: {"ts":"2024-01-01T12:00:00.123+0000","level":"info","thread":123,"msg":"graspd listening on ..."}
// The JSON "msg" is escaped (quotes, backslashes, control characters).

#include <string>

#include "absl/status/status.h"

namespace graspd::server {

/// Replaces spdlog's default logger. INVALID_ARGUMENT for an unknown format or level.
absl::Status ConfigureLogging(const std::string& format, const std::string& level);

/// `text` escaped for a JSON string body (exposed for tests).
std::string JsonEscape(const std::string& text);

}  // namespace graspd::server
