// Shared by the CLI subcommands: exit codes, the numeric option validators and small helpers.
#pragma once

#include <CLI/CLI.hpp>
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

// The one way the CLI checks numbers (README.md "Errors, exit codes and limits"): each numeric
// option carries one of these CLI11 validators, so that NaN, infinities and out-of-range values
// are refused while parsing (exit 2), with the flag, the value and the rule in the message
// ("--pitch-deg: value nan: must be a finite number"). Each also accepts what the option's
// variable accepts; the library's Options::Validate checks again.
CLI::Validator Finite();                       // any finite number
CLI::Validator InRange(double lo, double hi);  // finite, in [lo, hi]
CLI::Validator Positive();                     // finite, > 0
CLI::Validator NonNegative();                  // finite, >= 0
CLI::Validator NonNegativeInteger();           // a whole number >= 0 (no sign, no fraction)

// The one-line form of a message: line breaks (OpenCV's exceptions carry them) become spaces.
std::string OneLine(const std::string& message);

}  // namespace terranav::cli
