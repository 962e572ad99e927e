// Logging through a replaceable sink (stderr by default). The library never writes to stdout.
#pragma once

#include <functional>
#include <string_view>

#include "terranav/core/error.h"

namespace terranav {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3 };

using LogSink = std::function<void(LogLevel, std::string_view)>;

// Replaces the sink; an empty function restores the default (stderr, level >= kInfo, or the level
// named by TERRANAV_LOG_LEVEL=debug|info|warning|error). Thread-safe.
void SetLogSink(LogSink sink);
void SetLogLevel(LogLevel level);
LogLevel GetLogLevel();
void Log(LogLevel level, std::string_view message);

}  // namespace terranav

#define TN_LOG(level, msg)                                                    \
  do {                                                                        \
    if (static_cast<int>(::terranav::LogLevel::level) >=                      \
        static_cast<int>(::terranav::GetLogLevel())) {                        \
      ::terranav::Log(::terranav::LogLevel::level,                            \
                      (::terranav::internal::MessageBuilder() << msg).str()); \
    }                                                                         \
  } while (0)
