// Each subcommand registers itself on the top-level app from its own file.
#pragma once

#include <CLI/CLI.hpp>

namespace rubid::cli {

void RegisterSimulate(CLI::App& app);
void RegisterSweep(CLI::App& app);
void RegisterImport(CLI::App& app);
void RegisterInfo(CLI::App& app);
void RegisterSynth(CLI::App& app);
void RegisterFit(CLI::App& app);
void RegisterReport(CLI::App& app);
void RegisterCheck(CLI::App& app);
void RegisterPlot(CLI::App& app);
void RegisterMap(CLI::App& app);
void RegisterBranch(CLI::App& app);
void RegisterStudy(CLI::App& app);

// Exit code of the subcommand that ran (set by the subcommand's callback).
int& ExitCode();

}  // namespace rubid::cli
