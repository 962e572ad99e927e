// Tests that need an EGL/OpenGL 4.5 context (render, sim, the raster horizon): without one they
// are skipped visibly, unless TERRANAV_REQUIRE_EGL=1 (set in CI, like TERRANAV_REQUIRE_GPU for
// Vulkan in vulkan_test.h), which makes the missing context a failure.
#pragma once

#include <gtest/gtest.h>

namespace terranav::testing {

bool EglRequired();  // TERRANAV_REQUIRE_EGL=1

}  // namespace terranav::testing

// In a test body: returns (skipping, or failing under TERRANAV_REQUIRE_EGL=1) when `context`, a
// render::EglContext pointer from EglContext::TryCreate(), is null.
#define TN_SKIP_WITHOUT_EGL(context)                                                        \
  do {                                                                                      \
    if (!(context)) {                                                                       \
      if (::terranav::testing::EglRequired()) {                                             \
        FAIL() << "no EGL/OpenGL 4.5 context, and TERRANAV_REQUIRE_EGL=1 forbids skipping " \
                  "(see the log for why)";                                                  \
      }                                                                                     \
      GTEST_SKIP() << "no EGL/OpenGL 4.5 context (see the log for why)";                    \
    }                                                                                       \
  } while (0)
