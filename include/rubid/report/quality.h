// The CI fit-quality gate behind `rubid check`: thresholds from a TOML file (fits/quality.toml,
// format in docs/quality-gate.md) checked against a fit result.
//
//   best_law = "piecewise"              # expected winner of the ranking
//   law = "piecewise"                   # law whose rms and parameters are checked (default: best_law)
//   max_rms = 1.5                       # weighted rms of that law, at most
//   max_heldout_rms = 2.0               # its held-out rms, at most
//   expect_unidentifiable = ["nu"]      # must be flagged not identifiable
//   [parameters]                        # each identifiable and inside [lo, hi], units allowed
//   Kc = ["1000k", "4000k"]
//   e = ["30um", "42um"]
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rubid/report/fit_summary.h"

namespace rubid {

struct ParameterRange {
  std::string name;
  std::string lo_text, hi_text;  // as written ("1000k"), parsed against the fit's k when checked
};

struct QualityThresholds {
  std::string source;                   // the TOML file
  std::optional<std::string> best_law;
  std::optional<std::string> law;
  std::optional<double> max_rms;        // -
  std::optional<double> max_heldout_rms;  // -
  std::vector<ParameterRange> parameters;
  std::vector<std::string> expect_unidentifiable;
};

// Reads and validates the thresholds. Errors name the file, the key and the problem (unknown
// key, wrong type, unknown law or parameter, a value with a bad unit, lo > hi, none set).
bool ReadQualityThresholds(const std::string& path, QualityThresholds* thresholds,
                           std::string* error);

struct ThresholdOutcome {
  std::string name;      // "best_law", "max_rms", "parameters.Kc", ...
  bool passed = false;
  std::string measured;  // the result's value, in user units
  std::string limit;     // the threshold
  std::string line;      // one line: "max_rms: rms of piecewise = 1.83, limit 1.5"
};

struct QualityOutcome {
  std::vector<ThresholdOutcome> checks;
  int failed() const;
};

// Checks every threshold (all of them, also after a failure). Fails (error names the result
// file and the missing field) when the result lacks what a threshold needs: the checked law,
// its held-out rms, a named parameter.
bool CheckQuality(const FitSummary& result, const QualityThresholds& thresholds,
                  QualityOutcome* outcome, std::string* error);

}  // namespace rubid
