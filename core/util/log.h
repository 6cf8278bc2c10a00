#pragma once
// Logging: spdlog behind one set-up call. Use HOST3R_LOG_INFO(...) etc. (fmt syntax).
// Messages go to stderr so that stdout stays free for command output.
#include <spdlog/spdlog.h>

#include <string_view>

namespace host3r::core {

enum class LogLevel { kTrace, kDebug, kInfo, kWarn, kError, kOff };

// Parses "trace|debug|info|warn|error|off"; throws InputError naming the value otherwise.
LogLevel parse_log_level(std::string_view name);
void set_log_level(LogLevel level);

}  // namespace host3r::core

#define HOST3R_LOG_DEBUG(...) ::spdlog::debug(__VA_ARGS__)
#define HOST3R_LOG_INFO(...) ::spdlog::info(__VA_ARGS__)
#define HOST3R_LOG_WARN(...) ::spdlog::warn(__VA_ARGS__)
#define HOST3R_LOG_ERROR(...) ::spdlog::error(__VA_ARGS__)
