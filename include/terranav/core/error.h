// Error types of terranav and the TN_CHECK macro. The library reports failures by exception
// (COLMAP-style throwing checks); it never calls exit/abort and never writes to stdout.
#pragma once

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace terranav {

// Base of every exception the library throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad options or arguments: the message names the field, the value and the rule.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

// Unreadable, malformed or inconsistent file: the message names the path and what was wrong.
class IoError : public Error {
 public:
  using Error::Error;
};

// No Vulkan device could be created (no loader, no ICD, or TERRANAV_VK_DEVICE matched nothing).
class DeviceUnavailableError : public Error {
 public:
  using Error::Error;
};

// A Vulkan call failed. result is the VkResult as an int (public headers do not include Vulkan).
class VulkanError : public Error {
 public:
  VulkanError(const std::string& what, int result) : Error(what), result_(result) {}
  int result() const noexcept { return result_; }

 private:
  int result_;
};

// VK_ERROR_DEVICE_LOST: the Context that raised it refuses further work.
class DeviceLostError : public VulkanError {
 public:
  using VulkanError::VulkanError;
};

namespace internal {
// Builds a message with operator<<; used by the TN_ macros.
class MessageBuilder {
 public:
  template <typename T>
  MessageBuilder& operator<<(const T& v) {
    stream_ << v;
    return *this;
  }
  std::string str() const { return stream_.str(); }

 private:
  std::ostringstream stream_;
};

// Option values that can be compared at all: every integer, finite floating-point values.
template <typename T>
bool OptionFinite(const T& v) {
  if constexpr (std::is_floating_point_v<T>) {
    return std::isfinite(v);
  } else {
    return true;
  }
}
}  // namespace internal

}  // namespace terranav

// TN_CHECK(cond, ExceptionType, message-stream): throws ExceptionType(message) when !cond.
//   TN_CHECK(n % 16 == 0, InvalidArgument, "Options.n=" << n << ": must be a multiple of 16");
#define TN_CHECK(cond, Exc, msg)                                                    \
  do {                                                                              \
    if (!(cond)) {                                                                  \
      throw ::terranav::Exc((::terranav::internal::MessageBuilder() << msg).str()); \
    }                                                                               \
  } while (0)

// Option checks, after COLMAP's CHECK_OPTION_*: one expression that is also its message, which
// names the options struct, the field, its value and the rule. A Validate() names its struct
// once with TN_OPTIONS_SCOPE; floating-point fields must also be finite.
//   void StereoMatcherOptions::Validate() const {
//     TN_OPTIONS_SCOPE("StereoMatcherOptions");
//     TN_CHECK_OPTION_IN(p1, 0, 1000);  // InvalidArgument "StereoMatcherOptions.p1=1200: must be
//     in [0, 1000]" TN_CHECK_OPTION(p2 > p1, p2, "must be > p1=" << p1);
#define TN_OPTIONS_SCOPE(name) [[maybe_unused]] static constexpr const char* tn_options_scope = name
#define TN_CHECK_OPTION(cond, field, rule)                                       \
  TN_CHECK(::terranav::internal::OptionFinite(field) && (cond), InvalidArgument, \
           tn_options_scope << "." #field "=" << (field) << ": " << rule)
#define TN_CHECK_OPTION_IN(field, lo, hi)                    \
  TN_CHECK_OPTION((field) >= (lo) && (field) <= (hi), field, \
                  "must be in [" << (lo) << ", " << (hi) << "]")
#define TN_CHECK_OPTION_GT(field, lo) TN_CHECK_OPTION((field) > (lo), field, "must be > " << (lo))
#define TN_CHECK_OPTION_GE(field, lo) TN_CHECK_OPTION((field) >= (lo), field, "must be >= " << (lo))
#define TN_CHECK_OPTION_LE(field, hi) TN_CHECK_OPTION((field) <= (hi), field, "must be <= " << (hi))

// TN_THROW(ExceptionType, message-stream): throws unconditionally.
#define TN_THROW(Exc, msg) \
  throw ::terranav::Exc((::terranav::internal::MessageBuilder() << msg).str())
