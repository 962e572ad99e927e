// Shared by the libFuzzer harnesses (README.md, "Fuzzing"): a reader may throw terranav::Error
// for any input (that is its contract: a clear message naming the file); anything else that
// escapes (std::bad_alloc, nlohmann's exceptions, std::out_of_range) is a defect, and so is any
// report of the address or undefined-behaviour sanitizer, a hang or a leak.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "terranav/core/error.h"
#include "terranav/core/log.h"

namespace terranav::fuzz {

inline std::string Bytes(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// The library's log lines (deprecation notes, GDAL debug) are noise at a million runs a minute.
inline void QuietLog() {
  static const bool once = [] {
    SetLogLevel(LogLevel::kError);
    return true;
  }();
  (void)once;
}

// Runs a reader; terranav::Error is an accepted outcome, anything else propagates (libFuzzer
// reports an uncaught exception as a crash and keeps the input).
template <typename F>
void Expect(F&& read) {
  try {
    read();
  } catch (const terranav::Error&) {
  }
}

}  // namespace terranav::fuzz
