// The plots a machinery-diagnostics engineer reads rub from (Bently practice), drawn by gnuplot
// like the report's other figures (plots.h): the Bode plot (1X amplitude and phase lag against
// speed), the polar plot (the 1X vector), the full-spectrum cascade (forward and reverse
// components per speed bin, stacked by speed) and the shaft centreline (orbit centre against
// speed). Measured series are markers, fitted or simulated ones lines, side by side in one figure.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rubid/fit/output.h"
#include "rubid/measurements/sweep.h"
#include "rubid/report/fit_summary.h"
#include "rubid/report/plots.h"

namespace rubid {

// One sweep's curves in user units, per speed bin in sweep order.
struct DiagnosticSeries {
  std::string label;     // legend text: "run_up measured", "rebound fit (up)"
  bool fitted = false;   // drawn as lines (fitted or simulated), else markers (measured)
  bool down = false;     // a down sweep: open markers, dashed lines
  std::string colour;    // "#rrggbb"; "" = black
  std::vector<double> speed_rpm;
  std::vector<double> amp_1x_x_um, amp_1x_y_um;        // 1X, um pk-pk
  std::vector<double> phase_1x_x_deg, phase_1x_y_deg;  // 1X phase lag (features.h), deg
  std::vector<double> mean_x_um, mean_y_um;            // orbit centre, um
  std::optional<FullSpectrumTable> spectrum;           // rows match speed_rpm
};

// The series drawn together (one clearance: measured and fitted, up and down).
struct DiagnosticGroup {
  std::string id;     // file-name part: "1" -> bode-1.svg
  std::string title;  // one line: "clearance 100 µm: ..."
  double clearance_m = 0.0;  // the stop, drawn on the centreline plot when near (0: none)
  std::vector<DiagnosticSeries> series;
};

enum class DiagnosticKind { kBode, kPolar, kCascade, kCentreline };
std::string_view DiagnosticKindName(DiagnosticKind k);  // "bode", "polar", "cascade", "centreline"
bool ParseDiagnosticKind(std::string_view text, DiagnosticKind* k);
inline constexpr DiagnosticKind kAllDiagnosticKinds[] = {DiagnosticKind::kBode, DiagnosticKind::kPolar,
                                                         DiagnosticKind::kCascade, DiagnosticKind::kCentreline};

// A measured or simulated sweep of a store as a series (columns of the reduced table and the
// full spectrum; a series lacking a column has it empty, and the plot says so).
DiagnosticSeries SeriesFromSweep(const Sweep& sweep, bool fitted);

// The report's groups: per clearance of the fit (sweeps grouped as the pk-pk figures group
// them), each sweep's measured curves (markers) and best_law's fitted ones (lines), read from
// fit.h5 (ReadFitH5Curves). Sweeps that fit.h5 lacks are left out.
std::vector<DiagnosticGroup> DiagnosticGroupsFromFit(const FitSummary& result, const std::string& best_law,
                                                     const std::vector<FitH5Sweep>& curves);

// Draws each kind for each group: files "<kind>-<id>.svg" (or .png). Fails when gnuplot is
// missing or fails, naming the problem; a group without data of a kind gets a figure saying so.
bool MakeDiagnosticPlots(const std::vector<DiagnosticGroup>& groups,
                         const std::vector<DiagnosticKind>& kinds, const PlotOptions& options,
                         PlotFormat format, std::vector<PlotFile>* plots, std::string* error);

}  // namespace rubid
