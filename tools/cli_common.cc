#include "cli_common.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

namespace terranav::cli {
namespace {

// Parses the whole text as a number; false for trailing characters or an empty text.
bool ParseNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(begin, &end);
  while (*end == ' ') ++end;
  return end != begin && *end == '\0';
}

std::string Show(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

CLI::Validator NumberValidator(double lo, bool lo_open, double hi, const std::string& rule,
                               const std::string& description) {
  return CLI::Validator(
      [lo, lo_open, hi, rule](std::string& text) -> std::string {
        double v = 0;
        if (!ParseNumber(text, &v)) return "value '" + text + "': not a number";
        if (!std::isfinite(v)) return "value " + text + ": must be a finite number";
        if (v < lo || (lo_open && v == lo) || v > hi) return "value " + text + ": " + rule;
        return std::string();
      },
      description, "number");
}

}  // namespace

void PrintLine(const std::string& line) { std::cout << line << '\n'; }

CLI::Validator Finite() {
  const double inf = std::numeric_limits<double>::infinity();
  return NumberValidator(-inf, false, inf, "", "FINITE");
}

CLI::Validator InRange(double lo, double hi) {
  return NumberValidator(lo, false, hi, "must be in [" + Show(lo) + ", " + Show(hi) + "]",
                         "in [" + Show(lo) + ", " + Show(hi) + "]");
}

CLI::Validator Positive() {
  return NumberValidator(0, true, std::numeric_limits<double>::infinity(), "must be > 0", "> 0");
}

CLI::Validator NonNegative() {
  return NumberValidator(0, false, std::numeric_limits<double>::infinity(), "must be >= 0", ">= 0");
}

CLI::Validator NonNegativeInteger() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
          return "value '" + text + "': must be a whole number >= 0";
        return std::string();
      },
      "INTEGER >= 0", "whole number");
}

std::string OneLine(const std::string& message) {
  std::string out;
  out.reserve(message.size());
  for (char c : message) {
    if (c == '\n' || c == '\r') {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += c;
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

}  // namespace terranav::cli
