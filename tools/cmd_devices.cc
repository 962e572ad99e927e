// terranav devices [--json]: name, type, driver and key limits of each Vulkan device.
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "terranav/gpu/context.h"

namespace terranav::cli {

void AddDevicesCommand(CLI::App& app, Runner* run) {
  auto* cmd = app.add_subcommand("devices", "List the Vulkan devices and their key limits");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "Print as JSON");
  cmd->callback([run, json] {
    *run = [json]() -> int {
      const std::vector<gpu::DeviceInfo> devices = gpu::ListDevices();
      if (*json) {
        nlohmann::json out = nlohmann::json::array();
        for (const gpu::DeviceInfo& d : devices) {
          out.push_back(
              {{"name", d.name},
               {"type", d.type},
               {"driver", d.driver_name},
               {"driver_info", d.driver_info},
               {"api_version", d.api_version},
               {"vendor_id", d.vendor_id},
               {"device_id", d.device_id},
               {"max_workgroup_size",
                {d.max_workgroup_size[0], d.max_workgroup_size[1], d.max_workgroup_size[2]}},
               {"max_workgroup_invocations", d.max_workgroup_invocations},
               {"max_workgroup_count",
                {d.max_workgroup_count[0], d.max_workgroup_count[1], d.max_workgroup_count[2]}},
               {"max_storage_buffer_range", d.max_storage_buffer_range},
               {"max_shared_memory_bytes", d.max_shared_memory_bytes},
               {"max_push_constants_bytes", d.max_push_constants_bytes},
               {"subgroup_size", d.subgroup_size},
               {"timestamp_period_ns", d.timestamp_period_ns},
               {"device_local_bytes", d.device_local_bytes},
               {"unified_memory", d.unified_memory}});
        }
        PrintLine(out.dump(2));
        return kExitOk;
      }
      if (devices.empty()) {
        PrintLine("no Vulkan devices");
        return kExitDevice;
      }
      for (size_t i = 0; i < devices.size(); ++i) {
        const gpu::DeviceInfo& d = devices[i];
        PrintLine("[" + std::to_string(i) + "] " + d.name + " (" + d.type + ", driver " +
                  d.driver_name + " " + d.driver_info + ", Vulkan " + d.api_version + ")");
        PrintLine("    workgroup size max " + std::to_string(d.max_workgroup_size[0]) + "x" +
                  std::to_string(d.max_workgroup_size[1]) + "x" +
                  std::to_string(d.max_workgroup_size[2]) + ", invocations " +
                  std::to_string(d.max_workgroup_invocations) + ", groups per dimension " +
                  std::to_string(d.max_workgroup_count[0]));
        PrintLine("    storage buffer range " + std::to_string(d.max_storage_buffer_range >> 20) +
                  " MiB, shared memory " + std::to_string(d.max_shared_memory_bytes >> 10) +
                  " KiB, push constants " + std::to_string(d.max_push_constants_bytes) +
                  " B, subgroup " + std::to_string(d.subgroup_size));
        PrintLine("    device-local memory " + std::to_string(d.device_local_bytes >> 20) + " MiB" +
                  (d.unified_memory ? " (host-visible: no staging copies)" : "") +
                  ", timestamp period " + std::to_string(d.timestamp_period_ns) + " ns");
      }
      return kExitOk;
    };
  });
}

}  // namespace terranav::cli
