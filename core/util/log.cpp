#include "core/util/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include "core/util/check.h"

namespace host3r::core {

LogLevel parse_log_level(std::string_view name) {
  if (name == "trace") return LogLevel::kTrace;
  if (name == "debug") return LogLevel::kDebug;
  if (name == "info") return LogLevel::kInfo;
  if (name == "warn") return LogLevel::kWarn;
  if (name == "error") return LogLevel::kError;
  if (name == "off") return LogLevel::kOff;
  throw_input_error("log level '{}': expected one of trace, debug, info, warn, error, off", name);
}

void set_log_level(LogLevel level) {
  static const bool installed = [] {
    auto logger = spdlog::stderr_color_mt("host3r");
    logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    spdlog::set_default_logger(logger);
    return true;
  }();
  (void)installed;
  constexpr spdlog::level::level_enum kMap[] = {spdlog::level::trace, spdlog::level::debug,
                                                spdlog::level::info,  spdlog::level::warn,
                                                spdlog::level::err,   spdlog::level::off};
  spdlog::set_level(kMap[static_cast<int>(level)]);
}

}  // namespace host3r::core
