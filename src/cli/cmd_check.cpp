// rubid check: the CI fit-quality gate. Exit 0 when DIR/result.json meets every threshold,
// 1 when any fails (each printed with the measured value and the limit), 2 when the threshold
// file or the result cannot be used.
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "rubid/report/fit_summary.h"
#include "rubid/report/quality.h"

namespace rubid::cli {

void RegisterCheck(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "check", "Check a fit against quality thresholds (exit 0 pass, 1 a threshold failed, "
               "2 bad thresholds or result)");
  struct Opts {
    std::string result;
    std::string thresholds = "fits/quality.toml";
    bool quiet = false;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("result", o->result, "The fit's result.json, or its folder")->required();
  cmd->add_option("--thresholds", o->thresholds, "Thresholds (TOML; docs/quality-gate.md)")
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", o->quiet, "Print the failed thresholds only");
  cmd->callback([o]() {
    o->result = ResultJsonPath(o->result);
    std::string error;
    QualityThresholds thresholds;
    FitSummary result;
    QualityOutcome outcome;
    if (!ReadQualityThresholds(o->thresholds, &thresholds, &error) ||
        !ReadFitSummary(o->result, &result, &error) ||
        !CheckQuality(result, thresholds, &outcome, &error)) {
      std::cerr << "rubid check: error: " << error << "\n";
      ExitCode() = 2;
      return;
    }
    for (const ThresholdOutcome& c : outcome.checks) {
      if (c.passed && o->quiet) continue;
      std::cout << (c.passed ? "pass  " : "FAIL  ") << c.line << "\n";  // in order, one stream
    }
    const int failed = outcome.failed();
    std::cout << "rubid check: " << outcome.checks.size() - failed << " passed, " << failed
              << " failed (" << o->thresholds << " against " << o->result << ")\n";
    ExitCode() = failed ? 1 : 0;
  });
}

}  // namespace rubid::cli
