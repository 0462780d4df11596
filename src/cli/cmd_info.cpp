// rubid info: what a measurement store holds, sweep by sweep.
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "measurement_args.h"
#include "rubid/measurements/store.h"

namespace rubid::cli {
namespace {

int RunInfo(const std::string& path) {
  std::vector<Sweep> sweeps;
  std::string error;
  if (!ReadStore(path, false, &sweeps, &error)) {
    std::cerr << "rubid info: error: " << error << "\n";
    return 1;
  }
  int synthetic = 0;
  for (const Sweep& s : sweeps) synthetic += s.info.synthetic;
  std::cout << path << ": " << kStoreFormat << " version " << kStoreFormatVersion << ", "
            << Fixed(std::filesystem::file_size(path) / 1e6, 2) << " MB, " << sweeps.size()
            << " sweep" << (sweeps.size() == 1 ? "" : "s");
  if (synthetic > 0)
    std::cout << "; " << synthetic << " SYNTHETIC (made by rubid, not recorded on a rig)";
  std::cout << "\n";
  for (const Sweep& s : sweeps) std::cout << DescribeSweep(s, true);
  return 0;
}

}  // namespace

void RegisterInfo(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("info", "Show what a measurement store holds, sweep by sweep.");
  cmd->add_option("file", *path, "measurement store (HDF5)")->required();
  cmd->callback([path] { ExitCode() = RunInfo(*path); });
}

}  // namespace rubid::cli
