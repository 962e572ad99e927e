#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <random>

#include "testing/data.h"
#include "testing/egl_test.h"
#include "testing/images.h"
#include "testing/vulkan_test.h"

namespace terranav::testing {

std::string DataDir() {
  if (const char* env = std::getenv("TERRANAV_DATA_DIR"); env != nullptr && *env != '\0') {
    return std::filesystem::is_directory(env) ? std::string(env) : std::string();
  }
  const char* src = std::getenv("TERRANAV_SOURCE_DIR");
  const std::filesystem::path root = src != nullptr
                                         ? std::filesystem::path(src)
                                         : std::filesystem::path(TERRANAV_SOURCE_DIR_DEFAULT);
  const std::filesystem::path shared = root / ".." / "shared" / "data";
  std::error_code ec;
  if (std::filesystem::is_directory(shared, ec)) {
    return std::filesystem::weakly_canonical(shared, ec).string();
  }
  return std::string();
}

namespace {
struct TempRoot {
  std::filesystem::path path;
  TempRoot() {
    std::random_device rd;
    path = std::filesystem::temp_directory_path() /
           ("terranav-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path);
  }
  ~TempRoot() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};
}  // namespace

CommandResult RunCommand(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  CommandResult r;
  if (p == nullptr) return r;
  std::array<char, 4096> buf;
  while (fgets(buf.data(), buf.size(), p) != nullptr) r.out += buf.data();
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string TempDir() {
  static TempRoot root;
  static int counter = 0;
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  const std::filesystem::path dir = root.path / std::to_string(counter++);
  std::filesystem::create_directories(dir);
  return dir.string();
}

Image<uint8_t> TexturedImage(int width, int height, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> freq(0.05, 0.6), phase(0, 6.283), amp(10, 40);
  std::normal_distribution<double> noise(0, 6);
  struct Wave {
    double fx, fy, ph, a;
  };
  Wave waves[6];
  for (Wave& w : waves) w = {freq(rng), freq(rng), phase(rng), amp(rng)};
  Image<uint8_t> img(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      double v = 128;
      for (const Wave& w : waves) v += w.a * std::sin(w.fx * x + w.fy * y + w.ph) / 3.0;
      v += noise(rng);
      img(x, y) = static_cast<uint8_t>(std::clamp(v, 0.0, 255.0));
    }
  }
  return img;
}

bool GpuRequired() {
  const char* env = std::getenv("TERRANAV_REQUIRE_GPU");
  return env != nullptr && std::string(env) == "1";
}

bool EglRequired() {
  const char* env = std::getenv("TERRANAV_REQUIRE_EGL");
  return env != nullptr && std::string(env) == "1";
}

std::shared_ptr<gpu::Context> TestContext() {
  static std::once_flag once;
  static std::shared_ptr<gpu::Context> ctx;
  std::call_once(once, [] {
    gpu::ContextOptions options;
    options.validation = 1;
    ctx = gpu::Context::TryCreate(options);
  });
  return ctx;
}

void VulkanTest::SetUp() {
  ctx_ = TestContext();
  if (!ctx_) {
    if (GpuRequired()) {
      FAIL() << "no Vulkan device, and TERRANAV_REQUIRE_GPU=1 forbids skipping";
    }
    GTEST_SKIP() << "no Vulkan device (install mesa-vulkan-drivers for lavapipe)";
  }
  ASSERT_TRUE(ctx_->validation_enabled())
      << "validation layers unavailable: install vulkan-validationlayers";
  ctx_->ResetValidationErrors();
}

void VulkanTest::TearDown() {
  if (!ctx_) return;
  const uint64_t errors = ctx_->validation_error_count();
  std::string messages;
  for (const std::string& m : ctx_->validation_messages()) messages += "\n  " + m;
  EXPECT_EQ(errors, 0u) << "Vulkan validation errors during the test:" << messages;
}

}  // namespace terranav::testing
