#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "terranav/core/backend.h"
#include "terranav/core/error.h"
#include "terranav/core/log.h"
#include "terranav/core/timing.h"

namespace terranav {
namespace {

TEST(Backend, ParseAndName) {
  for (Backend b : {Backend::kAuto, Backend::kCpu, Backend::kCpuReference, Backend::kVulkan}) {
    EXPECT_EQ(ParseBackend(BackendName(b)), b);
  }
  try {
    ParseBackend("cuda", "--backend");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("--backend='cuda'"), std::string::npos);
  }
}

TEST(TimingReport, AccumulatesInOrder) {
  TimingReport r;
  r.Add("census", 1.0);
  r.Add("cost", 2.5);
  r.Add("census", 0.5);
  ASSERT_EQ(r.stages().size(), 2u);
  EXPECT_EQ(r.stages()[0].stage, "census");
  EXPECT_DOUBLE_EQ(r.Get("census"), 1.5);
  EXPECT_DOUBLE_EQ(r.TotalMs(), 4.0);
  EXPECT_EQ(r.ToString(), "census 1.50 ms, cost 2.50 ms, total 4.00 ms");
  { ScopedStageTimer t(r, "scoped"); }
  EXPECT_GE(r.Get("scoped"), 0.0);
  EXPECT_EQ(r.stages().size(), 3u);
}

TEST(Log, SinkReceivesMessagesAtOrAboveLevel) {
  std::vector<std::string> got;
  SetLogSink([&](LogLevel, std::string_view m) { got.emplace_back(m); });
  const LogLevel old = GetLogLevel();
  SetLogLevel(LogLevel::kWarning);
  TN_LOG(kInfo, "hidden " << 1);
  TN_LOG(kWarning, "shown " << 2);
  SetLogLevel(old);
  SetLogSink(nullptr);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], "shown 2");
}

TEST(Errors, CheckMacroThrowsTypedMessage) {
  const int n = 70;
  try {
    TN_CHECK(n % 16 == 0, InvalidArgument, "Options.n=" << n << ": must be a multiple of 16");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "Options.n=70: must be a multiple of 16");
  }
  EXPECT_THROW(TN_THROW(IoError, "x"), Error);
  const DeviceLostError lost("gone", -4);
  EXPECT_EQ(lost.result(), -4);
  EXPECT_NE(dynamic_cast<const VulkanError*>(&lost), nullptr);
}

struct ToyOptions {
  int paths = 4;
  double step_m = 0.5;
  float gain = 1;
  void Validate() const {
    TN_OPTIONS_SCOPE("ToyOptions");
    TN_CHECK_OPTION_IN(paths, 1, 8);
    TN_CHECK_OPTION_GT(step_m, 0);
    TN_CHECK_OPTION(gain >= 0, gain, "must be >= 0 (0: off)");
  }
};

std::string ValidateMessage(const ToyOptions& o) {
  try {
    o.Validate();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

TEST(Errors, OptionChecksNameStructFieldValueAndRule) {
  EXPECT_EQ(ValidateMessage({}), "");
  EXPECT_EQ(ValidateMessage({.paths = 9}), "ToyOptions.paths=9: must be in [1, 8]");
  EXPECT_EQ(ValidateMessage({.paths = 0}), "ToyOptions.paths=0: must be in [1, 8]");
  EXPECT_EQ(ValidateMessage({.paths = 8}), "");
  EXPECT_EQ(ValidateMessage({.step_m = 0}), "ToyOptions.step_m=0: must be > 0");
  EXPECT_EQ(ValidateMessage({.gain = -1}), "ToyOptions.gain=-1: must be >= 0 (0: off)");
  // Not finite: refused even where the comparison alone would pass.
  EXPECT_EQ(ValidateMessage({.step_m = std::numeric_limits<double>::infinity()}),
            "ToyOptions.step_m=inf: must be > 0");
  EXPECT_EQ(ValidateMessage({.step_m = std::nan("")}), "ToyOptions.step_m=nan: must be > 0");
}

}  // namespace
}  // namespace terranav
