#include <gtest/gtest.h>

#include "terranav/core/backend.h"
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

}  // namespace
}  // namespace terranav
