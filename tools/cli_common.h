// Shared by the CLI subcommands: exit codes and small helpers.
#pragma once

#include <string>

namespace terranav::cli {

// Exit codes: 0 success, 1 a check failed (selftest), 2 bad arguments, 3 I/O, 4 device.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitIo = 3;
inline constexpr int kExitDevice = 4;

// Prints one line to stdout (the CLI's output; the library itself never writes to stdout).
void PrintLine(const std::string& line);

}  // namespace terranav::cli
