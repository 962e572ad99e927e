// Subcommands of the terranav CLI. Each cmd_<name>.cc defines one Add<Name>Command, which adds a
// CLI11 subcommand to app and, when that subcommand is chosen, sets *run to the action. main.cc
// calls every Add function; exit codes are in cli_common.h.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace terranav::cli {

using Runner = std::function<int()>;

void AddDevicesCommand(CLI::App& app, Runner* run);
void AddSelftestCommand(CLI::App& app, Runner* run);

}  // namespace terranav::cli
