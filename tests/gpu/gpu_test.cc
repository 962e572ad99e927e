// The Vulkan runtime: context, buffers and arenas, transfers with strides, dispatch with
// automatic barriers, limits checks, timestamps, and spirv-val over every embedded blob.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numeric>

#include "abi.h"
#include "gpu/buffer.h"
#include "gpu/device_image.h"
#include "gpu/kernel.h"
#include "gpu/recorder.h"
#include "gpu/shader_registry.h"
#include "testing/data.h"
#include "testing/images.h"
#include "testing/vulkan_test.h"

namespace terranav::gpu {
namespace {

using testing::VulkanTest;

TEST(ShaderRegistry, EveryBlobPassesSpirvVal) {
  ASSERT_FALSE(AllShaders().empty());
  const std::string dir = testing::TempDir();
  for (const ShaderBlob& blob : AllShaders()) {
    ASSERT_FALSE(blob.code.empty()) << blob.name;
    EXPECT_EQ(blob.code[0], 0x07230203u) << blob.name << ": not SPIR-V (magic)";
    const std::string path = dir + "/blob.spv";
    {
      std::ofstream out(path, std::ios::binary);
      out.write(reinterpret_cast<const char*>(blob.code.data()),
                static_cast<std::streamsize>(blob.code.size_bytes()));
    }
    const std::string cmd =
        std::string(TERRANAV_SPIRV_VAL) + " --target-env vulkan1.2 " + path + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << blob.name << " fails spirv-val";
  }
  EXPECT_THROW(FindShader("no/such.comp"), InvalidArgument);
}

TEST(Context, ListsDevicesAndRespectsFilter) {
  std::vector<DeviceInfo> devices;
  try {
    devices = ListDevices();
  } catch (const DeviceUnavailableError& e) {
    if (testing::GpuRequired()) FAIL() << e.what();
    GTEST_SKIP() << e.what();
  }
  if (devices.empty()) {
    if (testing::GpuRequired()) FAIL() << "no Vulkan device";
    GTEST_SKIP() << "no Vulkan device";
  }
  for (const DeviceInfo& d : devices) {
    EXPECT_FALSE(d.name.empty());
    EXPECT_GE(d.max_workgroup_invocations, 128u);
    EXPECT_GE(d.max_storage_buffer_range, 1u << 27);
  }
  ContextOptions options;
  options.device_filter = "no-such-device-name";
  options.validation = 0;
  try {
    Context::Create(options);
    FAIL() << "expected DeviceUnavailableError";
  } catch (const DeviceUnavailableError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-device-name"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Context::TryCreate(options), nullptr);
}

class GpuRuntime : public VulkanTest {};

TEST_F(GpuRuntime, ResolveBackend) {
  std::shared_ptr<Context> ctx = ctx_;
  EXPECT_EQ(ResolveBackend(Backend::kAuto, &ctx), Backend::kVulkan);
  EXPECT_EQ(ctx, ctx_);
  EXPECT_EQ(ResolveBackend(Backend::kCpu, &ctx), Backend::kCpu);
  EXPECT_EQ(ResolveBackend(Backend::kCpuReference, &ctx), Backend::kCpuReference);
}

TEST_F(GpuRuntime, BuffersSubAllocateFromArenas) {
  std::vector<Buffer> buffers;
  for (int i = 0; i < 300; ++i) buffers.emplace_back(ctx_, 1000 + i * 17);
  EXPECT_LE(gpu::ContextAccess::Of(*ctx_).arena->block_count(), 2u)
      << "300 small buffers should share one or two blocks";
  buffers.erase(buffers.begin() + 10, buffers.begin() + 200);  // free a run, then reuse it
  for (int i = 0; i < 100; ++i) buffers.emplace_back(ctx_, 4096);
  EXPECT_LE(gpu::ContextAccess::Of(*ctx_).arena->block_count(), 2u);
  EXPECT_THROW(Buffer(ctx_, 0), InvalidArgument);
  EXPECT_THROW(Buffer(ctx_, static_cast<size_t>(ctx_->info().max_storage_buffer_range) + 1),
               InvalidArgument);
  Buffer a(ctx_, 64);
  Buffer b = std::move(a);
  EXPECT_EQ(a.handle(), VK_NULL_HANDLE);
  EXPECT_NE(b.handle(), VK_NULL_HANDLE);
}

TEST_F(GpuRuntime, UploadDownloadWithPaddedStrides) {
  for (auto [w, h, host_stride, dev_stride] :
       {std::tuple{1, 1, -1, -1}, {7, 5, 9, -1}, {631, 479, 640, 700}}) {
    const Image<uint8_t> src = testing::RandomImage<uint8_t>(w, h, 11, 0, 255, host_stride);
    DeviceImage<uint8_t> d(ctx_, w, h, 1, dev_stride);
    Image<uint8_t> back(w, h, 1, 0, host_stride < 0 ? -1 : host_stride + 3);
    Recorder rec(ctx_);
    rec.Upload(d, src.view());
    rec.Download(d, back.view());
    rec.SubmitAndWait();
    EXPECT_TRUE(testing::ImagesEqual<uint8_t>(src, back)) << w << "x" << h;
  }
}

// Chained dispatches through one buffer (RAW and WAR hazards) must see each other's writes.
TEST_F(GpuRuntime, ChainedDispatchesAreOrderedByBarriers) {
  const uint32_t n = 100003;
  for (auto [lx, ly] : {std::pair{64u, 1u}, {8u, 8u}, {256u, 1u}}) {
    KernelSpec spec;
    spec.local_x = lx;
    spec.local_y = ly;
    spec.num_bindings = 2;
    spec.push_bytes = sizeof(abi::AddU32Push);
    std::shared_ptr<Kernel> add = Kernel::Get(ctx_, "gpu/add_u32.comp", spec);
    EXPECT_EQ(Kernel::Get(ctx_, "gpu/add_u32.comp", spec), add) << "kernels are cached";
    std::vector<uint32_t> host(n);
    std::iota(host.begin(), host.end(), 0u);
    Buffer a(ctx_, n * 4), b(ctx_, n * 4);
    std::vector<uint32_t> mid(n), out(n);
    Recorder rec(ctx_);
    rec.UploadBytes(a, host.data(), n * 4);
    // 2-D grid: invocation (x, y) handles element y * (groups.x * local_x) + x.
    Groups g;
    g.x = 4096 / lx;
    const uint32_t row = g.x * lx;
    g.y = ((n + row - 1) / row + ly - 1) / ly;
    for (int step = 0; step < 3; ++step) {  // a -> b (+1), b -> a (+2), a -> b (+3)
      const abi::AddU32Push push{n, static_cast<uint32_t>(step + 1), 0, 0};
      if (step % 2 == 0) {
        rec.Dispatch(*add, {a}, {b}, g, push);
      } else {
        rec.Dispatch(*add, {b}, {a}, g, push);
      }
      if (step == 1) rec.DownloadBytes(a, mid.data(), n * 4);
    }
    rec.DownloadBytes(b, out.data(), n * 4);
    rec.SubmitAndWait();
    for (uint32_t i = 0; i < n; i += 997) {
      ASSERT_EQ(mid[i], i + 3) << "local " << lx << "x" << ly << " index " << i;
      ASSERT_EQ(out[i], i + 6) << "local " << lx << "x" << ly << " index " << i;
    }
    EXPECT_EQ(out[n - 1], n - 1 + 6);
  }
}

TEST_F(GpuRuntime, FillAndReuseAfterWait) {
  Buffer a(ctx_, 4 * 33);
  std::vector<uint32_t> out(33);
  Recorder rec(ctx_);
  for (uint32_t word : {0xdeadbeefu, 7u}) {
    rec.Fill(a, word);
    rec.DownloadBytes(a, out.data(), out.size() * 4);
    rec.SubmitAndWait();
    for (uint32_t v : out) ASSERT_EQ(v, word);
  }
}

TEST_F(GpuRuntime, KernelLimitsAreCheckedWithNumbers) {
  KernelSpec spec;
  spec.num_bindings = 2;
  spec.push_bytes = sizeof(abi::AddU32Push);
  spec.local_x = ctx_->info().max_workgroup_size[0] + 1;
  try {
    Kernel::Get(ctx_, "gpu/add_u32.comp", spec);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("maxComputeWorkGroupSize"), std::string::npos) << e.what();
  }
  spec.local_x = 64;
  spec.push_bytes = 256;
  EXPECT_THROW(Kernel::Get(ctx_, "gpu/add_u32.comp", spec), InvalidArgument);
  spec.push_bytes = sizeof(abi::AddU32Push);
  std::shared_ptr<Kernel> k = Kernel::Get(ctx_, "gpu/add_u32.comp", spec);
  Buffer a(ctx_, 16);
  Recorder rec(ctx_);
  EXPECT_THROW(rec.Dispatch(*k, {a}, {}, Groups{1, 1, 1}, abi::AddU32Push{}), InvalidArgument);
  EXPECT_THROW(rec.Dispatch(*k, {a}, {a}, Groups{ctx_->info().max_workgroup_count[0] + 1, 1, 1},
                            abi::AddU32Push{}),
               InvalidArgument);
  uint32_t groups[3];
  EXPECT_THROW(k->GroupsFor(64u * (ctx_->info().max_workgroup_count[0] + 1), 1, 1, groups),
               InvalidArgument);
}

TEST_F(GpuRuntime, QueryTimerReportsStages) {
  if (ctx_->info().timestamp_period_ns <= 0) GTEST_SKIP() << "device has no compute timestamps";
  KernelSpec spec;
  spec.local_x = 64;
  spec.local_y = 1;
  spec.num_bindings = 2;
  spec.push_bytes = sizeof(abi::AddU32Push);
  std::shared_ptr<Kernel> k = Kernel::Get(ctx_, "gpu/add_u32.comp", spec);
  const uint32_t n = 1 << 20;
  Buffer a(ctx_, n * 4), b(ctx_, n * 4);
  Recorder rec(ctx_);
  rec.Fill(a, 1);
  {
    auto t = rec.Time("add");
    rec.Dispatch(*k, {a}, {b}, Groups{1024, n / (1024 * 64), 1}, abi::AddU32Push{n, 1, 0, 0});
  }
  rec.SubmitAndWait();
  ASSERT_EQ(rec.timing().stages().size(), 1u);
  EXPECT_EQ(rec.timing().stages()[0].stage, "add");
  EXPECT_GT(rec.timing().Get("add"), 0.0);
  EXPECT_LT(rec.timing().Get("add"), 10000.0);
}

}  // namespace
}  // namespace terranav::gpu
