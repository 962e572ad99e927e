// TERRANAV_REQUIRE_EGL=1 turns a missing EGL context into a failure (never a green skip), and
// without it the same test skips visibly: the EGL counterpart of tests/gpu/require_gpu_test.cc.
// Runs one render test with libglvnd pointed at no vendor library, so that no EGL display exists.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

#include "testing/data.h"

namespace {

using Result = terranav::testing::CommandResult;

Result RunRenderTest(const std::string& env) {
  const std::string cmd = env +
                          " __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent/terranav-no-egl.json " +
                          std::string(TERRANAV_EGL_BINARY) +
                          " --gtest_filter=HeightfieldRenderer.PlaneDepthMatchesPinholeGeometry";
  return terranav::testing::RunCommand(cmd);
}

TEST(RequireEgl, MissingContextFailsWhenRequired) {
  const Result r = RunRenderTest("TERRANAV_REQUIRE_EGL=1");
  if (r.out.find("no EGL/OpenGL 4.5 context") == std::string::npos && r.code == 0) {
    GTEST_SKIP() << "EGL still came up without a glvnd vendor (not libglvnd?):\n" << r.out;
  }
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("TERRANAV_REQUIRE_EGL=1 forbids skipping"), std::string::npos) << r.out;
}

TEST(RequireEgl, MissingContextSkipsVisiblyOtherwise) {
  const Result r = RunRenderTest("TERRANAV_REQUIRE_EGL=0");
  if (r.out.find("no EGL/OpenGL 4.5 context") == std::string::npos && r.code == 0 &&
      r.out.find("SKIPPED") == std::string::npos) {
    GTEST_SKIP() << "EGL still came up without a glvnd vendor (not libglvnd?):\n" << r.out;
  }
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("SKIPPED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no EGL/OpenGL 4.5 context"), std::string::npos) << r.out;
}

}  // namespace
