// terranav: the command-line tool. Catches terranav::Error, prints one clear line and exits with
// 2 (arguments), 3 (I/O) or 4 (device).
#include <iostream>

#include "cli_common.h"
#include "commands.h"
#include "terranav/core/error.h"
#include "terranav/core/thread_pool.h"

int main(int argc, char** argv) {
  using namespace terranav;
  CLI::App app{
      "terranav: stereo, elevation models, horizons and navigation for planetary landers and "
      "rovers"};
  app.set_version_flag("--version", std::string("terranav ") + TERRANAV_VERSION);
  app.require_subcommand(1);
  cli::Runner run;
  int threads = 0;
  try {
    // Global: `terranav --threads 2 stereo ...` or after the subcommand (fallthrough).
    app.add_option("--threads", threads,
                   "CPU threads for every CPU path (0: all cores); results do not change")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.fallthrough();
    cli::AddDevicesCommand(app, &run);
    cli::AddSelftestCommand(app, &run);
    cli::AddStereoCommand(app, &run);
    cli::AddSimulateCommand(app, &run);
    cli::AddTilesCommand(app, &run);
    cli::AddHorizonCommand(app, &run);
    cli::AddPlanCommand(app, &run);
    cli::AddOdometryCommand(app, &run);
    cli::AddDemCommand(app, &run);
    cli::AddCalibrateCommand(app, &run);
  } catch (const std::exception& e) {  // a CLI definition error is a bug; still no abort
    std::cerr << "terranav: internal error while setting up the command line: " << e.what() << '\n';
    return cli::kExitFailed;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // An unknown word where a subcommand belongs: name it and the choices.
    CLI::App* cur = &app;
    while (!cur->get_subcommands().empty()) cur = cur->get_subcommands().front();
    std::vector<std::string> rest = cur->remaining();
    if (rest.empty()) rest = app.remaining(true);  // fallthrough hands extras to the parent
    const std::vector<CLI::App*> choices = cur->get_subcommands([](CLI::App*) { return true; });
    if (!choices.empty() && !rest.empty() && !rest.front().empty() && rest.front()[0] != '-') {
      std::string names;
      for (const CLI::App* c : choices) names += (names.empty() ? "" : ", ") + c->get_name();
      std::cerr << "terranav: unknown command '" << rest.front() << "'"
                << (cur == &app ? "" : " after '" + cur->get_name() + "'")
                << " (commands: " << names << "; see --help)\n";
      return cli::kExitUsage;
    }
    std::cerr << "terranav: " << cli::OneLine(e.what()) << " (see --help)\n";
    return cli::kExitUsage;
  }
  try {
    SetNumThreads(threads);
    return run ? run() : cli::kExitUsage;
  } catch (const InvalidArgument& e) {
    std::cerr << "terranav: error: " << cli::OneLine(e.what()) << '\n';
    return cli::kExitUsage;
  } catch (const IoError& e) {
    std::cerr << "terranav: error: " << cli::OneLine(e.what()) << '\n';
    return cli::kExitIo;
  } catch (const DeviceUnavailableError& e) {
    std::cerr << "terranav: error: " << cli::OneLine(e.what()) << '\n';
    return cli::kExitDevice;
  } catch (const VulkanError& e) {
    std::cerr << "terranav: error: " << cli::OneLine(e.what()) << '\n';
    return cli::kExitDevice;
  } catch (const Error& e) {
    std::cerr << "terranav: error: " << cli::OneLine(e.what()) << '\n';
    return cli::kExitFailed;
  } catch (const std::exception& e) {
    std::cerr << "terranav: internal error: " << cli::OneLine(e.what()) << '\n';
    return cli::kExitFailed;
  }
}
