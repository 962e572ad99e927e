// VulkanTest: fixture for tests that need a Vulkan device (label gpu). Without a device the test
// is skipped visibly, unless TERRANAV_REQUIRE_GPU=1 (set in CI), which makes it a failure. Each
// test runs with validation layers on and asserts zero validation errors at teardown.
#pragma once

#include <gtest/gtest.h>

#include <memory>

#include "terranav/gpu/context.h"

namespace terranav::testing {

// The shared context of the test process (validation on), or null when there is no device.
std::shared_ptr<gpu::Context> TestContext();
bool GpuRequired();  // TERRANAV_REQUIRE_GPU=1

class VulkanTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;
  std::shared_ptr<gpu::Context> ctx_;
};

}  // namespace terranav::testing
