#include "terranav/core/log.h"

#include <cstdlib>
#include <cstring>
#include <iostream>
#include <mutex>
#include <string>

namespace terranav {
namespace {

LogLevel LevelFromEnv() {
  const char* env = std::getenv("TERRANAV_LOG_LEVEL");
  if (env == nullptr) return LogLevel::kInfo;
  if (std::strcmp(env, "debug") == 0) return LogLevel::kDebug;
  if (std::strcmp(env, "warning") == 0) return LogLevel::kWarning;
  if (std::strcmp(env, "error") == 0) return LogLevel::kError;
  return LogLevel::kInfo;
}

struct LogState {
  std::mutex mutex;
  LogSink sink;
  LogLevel level = LevelFromEnv();
};

LogState& State() {
  static LogState state;
  return state;
}

const char* LevelName(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarning:
      return "warning";
    case LogLevel::kError:
      return "error";
  }
  return "?";
}

}  // namespace

void SetLogSink(LogSink sink) {
  std::lock_guard<std::mutex> lock(State().mutex);
  State().sink = std::move(sink);
}

void SetLogLevel(LogLevel level) {
  std::lock_guard<std::mutex> lock(State().mutex);
  State().level = level;
}

LogLevel GetLogLevel() { return State().level; }

void Log(LogLevel level, std::string_view message) {
  LogState& s = State();
  std::lock_guard<std::mutex> lock(s.mutex);
  if (static_cast<int>(level) < static_cast<int>(s.level)) return;
  if (s.sink) {
    s.sink(level, message);
  } else {
    std::cerr << "terranav " << LevelName(level) << ": " << message << '\n';
  }
}

}  // namespace terranav
