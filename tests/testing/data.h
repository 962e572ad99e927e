// Test data locations. Real data lives in ../shared/data (never copied into the repository); a
// test that needs it calls RequireDataDir() and is skipped visibly when it is absent.
#pragma once

#include <string>

namespace terranav::testing {

// TERRANAV_DATA_DIR, else <source>/../shared/data when it exists, else "".
std::string DataDir();
// A fresh empty temporary directory, removed at process exit.
std::string TempDir();

// A shell command's exit code (-1 when it did not exit normally) and its output, stderr merged
// into stdout: how the CLI and the "required device" tests run a binary.
struct CommandResult {
  int code = -1;
  std::string out;
};
CommandResult RunCommand(const std::string& command);

}  // namespace terranav::testing

// Skips the current test (with the reason) when the shared data folder is missing.
#define TN_REQUIRE_DATA_DIR()                                                                 \
  do {                                                                                        \
    if (::terranav::testing::DataDir().empty()) {                                             \
      GTEST_SKIP() << "real data not found: set TERRANAV_DATA_DIR or provide ../shared/data"; \
    }                                                                                         \
  } while (0)
