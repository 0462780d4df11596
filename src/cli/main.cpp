// rubid: identify rotor-to-stator rub parameters from gap-sensor sweeps.
#include <exception>
#include <iostream>

#include "commands.h"
#include "rubid/version.h"

namespace rubid::cli {
int& ExitCode() {
  static int code = 0;
  return code;
}
}  // namespace rubid::cli

int main(int argc, char** argv) {
  CLI::App app{"rubid " RUBID_VERSION
               ": rotor-to-stator rub identification for the Bently Nevada RK-4 rotor kit.\n"
               "Units: SI unless a value carries its own (0.1mm, 36um, 2000k = 2000 x shaft k)."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(RUBID_VERSION));
  rubid::cli::RegisterSimulate(app);
  rubid::cli::RegisterSweep(app);
  rubid::cli::RegisterImport(app);
  rubid::cli::RegisterInfo(app);
  rubid::cli::RegisterSynth(app);
  rubid::cli::RegisterFit(app);
  rubid::cli::RegisterReport(app);
  rubid::cli::RegisterCheck(app);
  rubid::cli::RegisterPlot(app);
  rubid::cli::RegisterMap(app);
  rubid::cli::RegisterBranch(app);
  rubid::cli::RegisterStudy(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "rubid: error: " << e.what() << "\n";
    return 1;
  }
  return rubid::cli::ExitCode();
}
