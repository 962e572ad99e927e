// End-to-end tests of the terranav binary: help, version, devices, selftest, exit codes.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <string>

#include "testing/data.h"
#include "testing/vulkan_test.h"

namespace {

using CliRun = terranav::testing::CommandResult;

CliRun Exec(const std::string& args) {
  const std::string cmd = std::string(TERRANAV_CLI) + " " + args;
  return terranav::testing::RunCommand(cmd);
}

TEST(Cli, HelpAndVersion) {
  CliRun r = Exec("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("devices"), std::string::npos);
  EXPECT_NE(r.out.find("selftest"), std::string::npos);
  r = Exec("--version");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("terranav 0."), std::string::npos) << r.out;
}

TEST(Cli, BadArgumentsExitWith2) {
  EXPECT_EQ(Exec("no-such-command").code, 2);
  EXPECT_EQ(Exec("").code, 2);
  const CliRun r = Exec("selftest --backend cuda");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("cuda"), std::string::npos) << r.out;
}

TEST(Cli, SelftestCpuPasses) {
  const CliRun r = Exec("selftest --backend cpu");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("PASS"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("FAIL"), std::string::npos) << r.out;
}

class CliGpu : public terranav::testing::VulkanTest {};

TEST_F(CliGpu, DevicesListsTheDevice) {
  const CliRun r = Exec("devices --json");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find(ctx_->info().name), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max_storage_buffer_range"), std::string::npos);
}

TEST_F(CliGpu, SelftestVulkanPassesWithValidation) {
  const CliRun r = Exec("selftest --backend vulkan --json");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"failures\": 0"), std::string::npos) << r.out;
}

TEST(Cli, SelftestVulkanWithoutDeviceExitsWith4) {
  const CliRun r = terranav::testing::RunCommand(std::string("TERRANAV_VK_DEVICE=no-such-device ") +
                                                 TERRANAV_CLI + " selftest");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("no-such-device"), std::string::npos) << r.out;
}

}  // namespace
