// Subcommands of the terranav CLI. Each cmd_<name>.cc defines one Add<Name>Command, which adds a
// CLI11 subcommand to app and, when that subcommand is chosen, sets *run to the action. main.cc
// calls every Add function; exit codes are in cli_common.h.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <iostream>
#include <string>

namespace terranav::cli {

using Runner = std::function<int()>;

// The naming rule's transition (README.md "Naming rule"): an old option name stays one release as
// a hidden alias bound to the same variable; each use prints one deprecation line to stderr.
template <typename T>
CLI::Option* AddDeprecatedAlias(CLI::App* app, const std::string& old_name,
                                const std::string& new_name, T& variable) {
  CLI::Option* opt = app->add_option(old_name, variable, "Deprecated alias of " + new_name);
  opt->group("");  // hidden from --help
  opt->check(CLI::Validator(
      [old_name, new_name](std::string&) {
        std::cerr << "terranav: " << old_name << " is deprecated and will be removed; use "
                  << new_name << "\n";
        return std::string();
      },
      "", "deprecated"));
  return opt;
}

void AddDevicesCommand(CLI::App& app, Runner* run);
void AddSelftestCommand(CLI::App& app, Runner* run);
void AddStereoCommand(CLI::App& app, Runner* run);
void AddSimulateCommand(CLI::App& app, Runner* run);
void AddTilesCommand(CLI::App& app, Runner* run);
void AddPlanCommand(CLI::App& app, Runner* run);
void AddOdometryCommand(CLI::App& app, Runner* run);
// `dem` (cmd_dem.cc): the lander's site DEM from an acquisition.
void AddDemCommand(CLI::App& app, Runner* run);
// `calibrate` (cmd_calibrate.cc): the stereo head's relative calibration from a lander acquisition.
void AddCalibrateCommand(CLI::App& app, Runner* run);
// `simulate traverse --path-json` (cmd_plan.cc): drives a planned path over a terrain with the
// contact-plane model, prints the report (and writes it to report_path unless empty); exit 1 on a
// tip-over, collision or tether overrun.
int RunPlannedDrive(const std::string& path_json, const std::string& rover_json,
                    const std::function<double(double, double)>& height_at,
                    const std::string& report_path);
// `horizon` group with `horizon detect` (cmd_horizon.cc); it calls AddHorizonRenderSubcommand.
void AddHorizonCommand(CLI::App& app, Runner* run);
// `horizon render` (cmd_horizon_render.cc), added to the `horizon` group by cmd_horizon.cc.
void AddHorizonRenderSubcommand(CLI::App* horizon, Runner* run);
// `horizon view` (cmd_horizon_view.cc), added to the `horizon` group by cmd_horizon.cc.
void AddHorizonViewSubcommand(CLI::App* horizon, Runner* run);

}  // namespace terranav::cli
