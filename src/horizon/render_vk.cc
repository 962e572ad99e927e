// Vulkan horizon ray casting (shaders/horizon/render_raycast.comp) through a GPU tile atlas:
// fixed-size slots of heights and max mips, an indirection table per level (tile -> slot or
// -1), LRU reuse of slots between batches within a memory budget. Held against the CPU
// reference by tests/horizon/render_parity_test.cc (kHorizonParityRad).
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include "abi.h"
#include "gpu/buffer.h"
#include "gpu/kernel.h"
#include "gpu/recorder.h"
#include "horizon/internal/render_stages.h"
#include "terranav/core/error.h"
#include "terranav/core/log.h"

namespace terranav::horizon::internal {
namespace {

using TileKey = std::tuple<int, int, int>;  // level, tx, ty

class VulkanHorizonRenderer final : public HorizonRenderer {
 public:
  VulkanHorizonRenderer(std::shared_ptr<const terrain::TilePyramid> terrain,
                        const HorizonRenderOptions& options, std::shared_ptr<gpu::Context> ctx,
                        const VulkanTuning& tuning)
      : HorizonRenderer(std::move(terrain), options), ctx_(std::move(ctx)) {
    const terrain::PyramidIndex& ix = terrain_->index();
    table_ = BuildMarchTable(ix, options_);
    tile_size_ = ix.tile_size;
    while ((1 << tile_shift_) < tile_size_) ++tile_shift_;
    slot_heights_ = static_cast<uint32_t>((tile_size_ + 1) * (tile_size_ + 1));
    slot_mips_ = 0;
    for (int w = tile_size_; w >= 1; w /= 2) slot_mips_ += static_cast<uint32_t>(w * w);
    const size_t slot_bytes = (slot_heights_ + slot_mips_) * sizeof(float);
    const size_t range = ctx_->info().max_storage_buffer_range;
    size_t cap = options_.gpu_tile_budget_bytes / slot_bytes;
    TN_CHECK(cap >= 1, InvalidArgument,
             "HorizonRenderOptions.gpu_tile_budget_bytes="
                 << options_.gpu_tile_budget_bytes << ": smaller than one atlas slot ("
                 << slot_bytes << " bytes for tile size " << tile_size_ << ")");
    const size_t by_range = range / (slot_heights_ * sizeof(float));
    if (by_range < cap) {
      TN_LOG(kInfo, "horizon atlas: " << cap << " slots fit the budget, " << by_range
                                      << " fit maxStorageBufferRange (" << range
                                      << " bytes): using " << by_range);
      cap = by_range;
    }
    size_t present = 0;
    for (const terrain::LevelInfo& li : ix.levels)
      for (uint8_t q : li.present) present += q;
    capacity_ = std::max<size_t>(1, std::min(cap, present));
    heights_ = gpu::Buffer(ctx_, capacity_ * slot_heights_ * sizeof(float));
    mips_ = gpu::Buffer(ctx_, capacity_ * slot_mips_ * sizeof(float));
    slot_owner_.assign(capacity_, TileKey{-1, -1, -1});
    slot_last_use_.assign(capacity_, 0);

    // Static tables: levels, bands, samples.
    std::vector<abi::TerrainLevelGpu> levels;
    int offset = 0;
    for (const terrain::LevelInfo& li : ix.levels) {
      abi::TerrainLevelGpu g{};
      g.spacing_m = static_cast<float>(li.spacing_m);
      g.inv_spacing = static_cast<float>(1.0 / li.spacing_m);
      g.width = li.width;
      g.height = li.height;
      g.tiles_x = li.tiles_x;
      g.tiles_y = li.tiles_y;
      g.table_offset = offset;
      offset += li.tiles_x * li.tiles_y;
      levels.push_back(g);
    }
    table_entries_ = static_cast<size_t>(offset);
    std::vector<abi::MarchBandGpu> bands;
    for (const MarchBand& b : table_.bands) {
      abi::MarchBandGpu g{};
      g.level = b.level;
      g.start_m = static_cast<float>(b.start_m);
      g.end_m = static_cast<float>(std::min(b.end_m, 3.0e38));
      g.step_m = static_cast<float>(b.step_m);
      g.first = b.first;
      g.count = b.count;
      g.k0 = b.k0;
      bands.push_back(g);
    }
    num_samples_ = table_.size();
    std::vector<float> samples(std::max<size_t>(1, num_samples_) * 4, 0.f);
    std::vector<int32_t> band_of(std::max<size_t>(1, num_samples_), 0);
    for (size_t k = 0; k < num_samples_; ++k) {
      samples[4 * k] = static_cast<float>(table_.t_m[k]);
      samples[4 * k + 1] = static_cast<float>(table_.cos_phi[k]);
      samples[4 * k + 2] = static_cast<float>(table_.one_minus_cos[k]);
      samples[4 * k + 3] = static_cast<float>(
          table_.radius_m > 0 ? table_.radius_m * table_.sin_phi[k] : table_.t_m[k]);
      band_of[k] = table_.band_of[k];
    }
    if (bands.empty()) bands.push_back({});
    levels_ = gpu::Buffer(ctx_, levels.size() * sizeof(abi::TerrainLevelGpu));
    bands_ = gpu::Buffer(ctx_, bands.size() * sizeof(abi::MarchBandGpu));
    samples_ = gpu::Buffer(ctx_, samples.size() * sizeof(float));
    band_of_ = gpu::Buffer(ctx_, band_of.size() * sizeof(int32_t));
    gpu::Recorder rec(ctx_);
    rec.UploadBytes(levels_, levels.data(), levels.size() * sizeof(abi::TerrainLevelGpu));
    rec.UploadBytes(bands_, bands.data(), bands.size() * sizeof(abi::MarchBandGpu));
    rec.UploadBytes(samples_, samples.data(), samples.size() * sizeof(float));
    rec.UploadBytes(band_of_, band_of.data(), band_of.size() * sizeof(int32_t));
    rec.SubmitAndWait();

    gpu::KernelSpec spec;
    spec.local_x = tuning.local_x;
    spec.local_y = tuning.local_y;
    spec.num_bindings = 10;
    spec.push_bytes = sizeof(abi::HorizonRayPush);
    kernel_ = gpu::Kernel::Get(ctx_, "horizon/render_raycast.comp", spec);
  }

  Backend backend() const override { return Backend::kVulkan; }

  std::vector<HorizonProfile> DoProfilesOver(std::span<const Observer> observers,
                                             std::span<const double> eye_z_m,
                                             std::span<const double> starts, double step_rad,
                                             int count) override {
    std::vector<HorizonProfile> out(observers.size());
    const std::span<const double> zs = eye_z_m;
    // Chunks of observers whose tiles fit the atlas.
    size_t i = 0;
    while (i < observers.size()) {
      size_t j = std::min(observers.size(), i + kMaxObserversPerDispatch);
      ResidentTerrain rt;
      while (true) {
        std::vector<double> xs, ys;
        for (size_t k = i; k < j; ++k) {
          xs.push_back(observers[k].x_m);
          ys.push_back(observers[k].y_m);
        }
        {
          ScopedStageTimer t(timing_, "residency");
          rt = PinTiles(*terrain_, table_, xs, ys);
        }
        if (rt.keep.size() <= capacity_) break;
        TN_CHECK(j - i > 1, InvalidArgument,
                 "HorizonRenderOptions.gpu_tile_budget_bytes="
                     << options_.gpu_tile_budget_bytes << ": one observer needs " << rt.keep.size()
                     << " tiles, the atlas holds " << capacity_);
        j = i + (j - i) / 2;
      }
      RunChunk(observers.subspan(i, j - i), zs.subspan(i, j - i), starts.subspan(i, j - i),
               step_rad, count, rt, std::span<HorizonProfile>(out).subspan(i, j - i));
      i = j;
    }
    return out;
  }

 private:
  static constexpr size_t kMaxObserversPerDispatch = 4096;

  void RunChunk(std::span<const Observer> observers, std::span<const double> zs,
                std::span<const double> starts, double step_rad, int count,
                const ResidentTerrain& rt, std::span<HorizonProfile> out) {
    ++batch_;
    const terrain::PyramidIndex& ix = terrain_->index();
    std::vector<int32_t> table(table_entries_, -1);
    gpu::Recorder rec(ctx_);
    {
      ScopedStageTimer t(timing_, "atlas");
      // Pinned tiles in this chunk: keep resident ones, then give the others free or LRU slots.
      std::vector<std::pair<TileKey, const terrain::Tile*>> need;
      for (size_t l = 0; l < rt.levels.size(); ++l) {
        const ResidentTerrain::Level& lv = rt.levels[l];
        for (int ty = 0; ty < lv.tiles_y; ++ty)
          for (int tx = 0; tx < lv.tiles_x; ++tx) {
            const terrain::Tile* tile = lv.tiles[static_cast<size_t>(ty) * lv.tiles_x + tx];
            if (tile) need.push_back({TileKey{static_cast<int>(l), tx, ty}, tile});
          }
      }
      std::vector<const terrain::Tile*> missing_tiles;
      std::vector<TileKey> missing;
      for (auto& [key, tile] : need) {
        auto it = slot_of_.find(key);
        if (it != slot_of_.end()) {
          slot_last_use_[it->second] = batch_;
        } else {
          missing.push_back(key);
          missing_tiles.push_back(tile);
        }
      }
      for (size_t m = 0; m < missing.size(); ++m) {
        size_t slot = capacity_;
        uint64_t oldest = std::numeric_limits<uint64_t>::max();
        for (size_t s = 0; s < capacity_; ++s) {
          if (std::get<0>(slot_owner_[s]) < 0) {
            slot = s;
            break;
          }
          if (slot_last_use_[s] < batch_ && slot_last_use_[s] < oldest) {
            oldest = slot_last_use_[s];
            slot = s;
          }
        }
        TN_CHECK(slot < capacity_, InvalidArgument,
                 "horizon atlas: no free slot (internal budget error)");
        if (std::get<0>(slot_owner_[slot]) >= 0) {
          slot_of_.erase(slot_owner_[slot]);
          ++evictions_;
        }
        slot_owner_[slot] = missing[m];
        slot_last_use_[slot] = batch_;
        slot_of_[missing[m]] = slot;
        const terrain::Tile* tile = missing_tiles[m];
        rec.UploadBytes(heights_, tile->heights.data(), slot_heights_ * sizeof(float),
                        slot * slot_heights_ * sizeof(float));
        std::vector<float> mips;
        mips.reserve(slot_mips_);
        for (const auto& mm : tile->max_mips) mips.insert(mips.end(), mm.begin(), mm.end());
        rec.UploadBytes(mips_, mips.data(), slot_mips_ * sizeof(float),
                        slot * slot_mips_ * sizeof(float));
        ++uploads_;
      }
      for (auto& [key, tile] : need) {
        const auto [l, tx, ty] = key;
        const terrain::LevelInfo& li = ix.levels[static_cast<size_t>(l)];
        int offset = 0;
        for (int k = 0; k < l; ++k)
          offset +=
              ix.levels[static_cast<size_t>(k)].tiles_x * ix.levels[static_cast<size_t>(k)].tiles_y;
        table[static_cast<size_t>(offset + ty * li.tiles_x + tx)] =
            static_cast<int32_t>(slot_of_.at(key));
      }
    }
    const size_t n_obs = observers.size();
    const size_t n_rays = n_obs * static_cast<size_t>(count);
    std::vector<float> obs(n_obs * 8, 0.f), dirs(n_rays * 2);
    const double s0 = ix.levels[0].spacing_m;
    for (size_t k = 0; k < n_obs; ++k) {
      // Whole level-0 posts plus metres (the shader's observer-relative arithmetic).
      const double ex = observers[k].x_m - ix.x0_m, sy = ix.y0_m - observers[k].y_m;
      const double pi = std::floor(ex / s0), pj = std::floor(sy / s0);
      obs[8 * k] = static_cast<float>(pi);
      obs[8 * k + 1] = static_cast<float>(ex - pi * s0);
      obs[8 * k + 2] = static_cast<float>(pj);
      obs[8 * k + 3] = static_cast<float>(sy - pj * s0);
      obs[8 * k + 4] = static_cast<float>(zs[k]);
      for (int a = 0; a < count; ++a) {
        const double az = starts[k] + a * step_rad;
        dirs[2 * (k * count + a)] = static_cast<float>(std::sin(az));
        dirs[2 * (k * count + a) + 1] = static_cast<float>(std::cos(az));
      }
    }
    gpu::Buffer d_table(ctx_, table.size() * sizeof(int32_t));
    gpu::Buffer d_obs(ctx_, obs.size() * sizeof(float));
    gpu::Buffer d_dirs(ctx_, dirs.size() * sizeof(float));
    gpu::Buffer d_out(ctx_, n_rays * 2 * sizeof(float));
    std::vector<float> result(n_rays * 2);
    rec.UploadBytes(d_table, table.data(), table.size() * sizeof(int32_t));
    rec.UploadBytes(d_obs, obs.data(), obs.size() * sizeof(float));
    rec.UploadBytes(d_dirs, dirs.data(), dirs.size() * sizeof(float));
    abi::HorizonRayPush push{};
    push.rays_per_observer = static_cast<uint32_t>(count);
    push.num_observers = static_cast<uint32_t>(n_obs);
    push.num_samples = static_cast<uint32_t>(num_samples_);
    push.num_levels = static_cast<uint32_t>(ix.num_levels());
    push.tile_size = static_cast<uint32_t>(tile_size_);
    push.tile_shift = static_cast<uint32_t>(tile_shift_);
    push.slot_heights = slot_heights_;
    push.slot_mips = slot_mips_;
    push.radius_m = static_cast<float>(table_.radius_m);
    push.skip_margin_m = 0.01f;
    push.skipping = 1;
    push.coarsen = table_.coarsen ? 1u : 0u;
    uint32_t groups[3];
    kernel_->GroupsFor(push.rays_per_observer, push.num_observers, 1, groups);
    {
      auto scope = rec.Time("raycast");
      rec.Dispatch(*kernel_,
                   {heights_, mips_, d_table, levels_, bands_, samples_, band_of_, d_obs, d_dirs},
                   {d_out}, gpu::Groups{groups[0], groups[1], 1}, push);
    }
    rec.DownloadBytes(d_out, result.data(), result.size() * sizeof(float));
    {
      ScopedStageTimer t(timing_, "gpu_wall");
      rec.SubmitAndWait();
    }
    for (const StageTiming& st : rec.timing().stages()) timing_.Add(st.stage, st.ms);
    for (size_t k = 0; k < n_obs; ++k) {
      HorizonProfile& p = out[k];
      p.start_azimuth_rad = starts[k];
      p.azimuth_step_rad = step_rad;
      p.eye_z_m = zs[k];
      p.elevation_rad.resize(static_cast<size_t>(count));
      p.distance_m.resize(static_cast<size_t>(count));
      for (int a = 0; a < count; ++a) {
        p.elevation_rad[static_cast<size_t>(a)] = result[2 * (k * count + a)];
        p.distance_m[static_cast<size_t>(a)] = result[2 * (k * count + a) + 1];
      }
    }
  }

  std::shared_ptr<gpu::Context> ctx_;
  std::shared_ptr<gpu::Kernel> kernel_;
  MarchTable table_;
  int tile_size_ = 0, tile_shift_ = 0;
  uint32_t slot_heights_ = 0, slot_mips_ = 0;
  size_t capacity_ = 0, table_entries_ = 0, num_samples_ = 0;
  gpu::Buffer heights_, mips_, levels_, bands_, samples_, band_of_;
  std::map<TileKey, size_t> slot_of_;
  std::vector<TileKey> slot_owner_;
  std::vector<uint64_t> slot_last_use_;
  uint64_t batch_ = 0;
  size_t uploads_ = 0, evictions_ = 0;
};

}  // namespace

std::unique_ptr<HorizonRenderer> CreateVulkanRenderer(
    std::shared_ptr<const terrain::TilePyramid> terrain, const HorizonRenderOptions& options,
    std::shared_ptr<gpu::Context> context, const VulkanTuning& tuning) {
  TN_CHECK(context != nullptr, DeviceUnavailableError,
           "HorizonRenderer: Vulkan requested without a device");
  return std::make_unique<VulkanHorizonRenderer>(std::move(terrain), options, std::move(context),
                                                 tuning);
}

}  // namespace terranav::horizon::internal
