// TERRANAV_REQUIRE_GPU=1 turns a missing device into a failure of the parity suite (never a
// green skip), and without it the same tests skip visibly. Runs census_parity_test with a device
// filter that matches nothing.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <string>

#include "testing/data.h"

namespace {

using Result = terranav::testing::CommandResult;

Result RunParity(const std::string& env) {
  const std::string cmd =
      env + " TERRANAV_VK_DEVICE=no-such-device " + std::string(TERRANAV_PARITY_BINARY);
  return terranav::testing::RunCommand(cmd);
}

TEST(RequireGpu, MissingDeviceFailsWhenRequired) {
  const Result r = RunParity("TERRANAV_REQUIRE_GPU=1");
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("TERRANAV_REQUIRE_GPU=1 forbids skipping"), std::string::npos) << r.out;
}

TEST(RequireGpu, MissingDeviceSkipsVisiblyOtherwise) {
  const Result r = RunParity("TERRANAV_REQUIRE_GPU=0");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("SKIPPED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no Vulkan device"), std::string::npos) << r.out;
}

}  // namespace
