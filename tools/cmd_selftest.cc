// terranav selftest [--backend vulkan|cpu] [--json]: every kernel against its CPU reference on
// generated data; PASS/FAIL per kernel with timings; exit 1 on any failure.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "terranav/core/error.h"
#include "terranav/gpu/selftest.h"
#include "terranav/horizon/selftest.h"
#include "terranav/stereo/selftest.h"

namespace terranav::cli {

void AddSelftestCommand(CLI::App& app, Runner* run) {
  auto* cmd = app.add_subcommand("selftest",
                                 "Run every kernel against its CPU reference on generated data");
  struct Args {
    std::string backend = "vulkan";
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  cmd->add_option("--backend", args->backend, "vulkan (current device) or cpu (fast CPU paths)")
      ->check(CLI::IsMember({"vulkan", "cpu"}));
  cmd->add_flag("--json", args->json, "Print the results as JSON");
  cmd->callback([run, args] {
    *run = [args]() -> int {
      const Backend backend = ParseBackend(args->backend, "--backend");
      std::shared_ptr<gpu::Context> ctx;
      if (backend == Backend::kVulkan)
        ctx = gpu::Context::Create();  // throws DeviceUnavailableError
      std::vector<gpu::SelftestCase> cases = stereo::Selftests();
      for (gpu::SelftestCase& c : horizon::Selftests()) cases.push_back(std::move(c));
      if (backend == Backend::kCpu) {
        std::erase_if(cases, [](const gpu::SelftestCase& c) { return c.vulkan_only; });
      }
      nlohmann::json results = nlohmann::json::array();
      int failures = 0;
      const std::string device = ctx ? ctx->info().name : std::string("cpu");
      if (!args->json)
        PrintLine("terranav selftest on " + device + " (backend " + args->backend + ")");
      for (const gpu::SelftestCase& c : cases) {
        gpu::SelftestOutcome o;
        try {
          o = c.run(backend, ctx);
        } catch (const Error& e) {
          o.pass = false;
          o.detail = std::string("error: ") + e.what();
        }
        if (ctx && ctx->validation_error_count() > 0) {
          o.pass = false;
          o.detail += "; " + std::to_string(ctx->validation_error_count()) + " validation errors";
          ctx->ResetValidationErrors();
        }
        failures += o.pass ? 0 : 1;
        results.push_back({{"kernel", c.name},
                           {"pass", o.pass},
                           {"detail", o.detail},
                           {"reference_ms", o.reference_ms},
                           {"tested_ms", o.tested_ms}});
        if (!args->json) {
          char line[256];
          std::snprintf(line, sizeof(line), "%-4s %-22s reference %8.2f ms  %s %8.2f ms  %s",
                        o.pass ? "PASS" : "FAIL", c.name.c_str(), o.reference_ms,
                        args->backend.c_str(), o.tested_ms, o.detail.c_str());
          PrintLine(line);
        }
      }
      if (args->json) {
        PrintLine(nlohmann::json{{"device", device},
                                 {"backend", args->backend},
                                 {"results", results},
                                 {"failures", failures}}
                      .dump(2));
      } else {
        PrintLine(std::to_string(cases.size() - failures) + " passed, " + std::to_string(failures) +
                  " failed");
      }
      return failures == 0 ? kExitOk : kExitFailed;
    };
  });
}

}  // namespace terranav::cli
