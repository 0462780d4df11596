// The bifurcation diagram's drawing, shared by `rubid branch --svg` (branch_plot.h) and the
// report's diagram of the best law (bifurcation_plots.h).
#pragma once

#include <string>
#include <vector>

#include "gnuplot_run.h"
#include "rubid/bifurcation/continuation.h"

namespace rubid::report_internal {

// A measured sweep's pk-pk drawn under the branches (markers: filled up, open down).
struct MeasuredPkPk {
  std::string label;
  bool down = false;
  std::vector<double> speed_rpm, pp_x_um, pp_y_um;
};

// How close two marked points of the same kind are in the continued coordinate to be one:
// 0.1 rpm in speed (the location accuracy), 1e-4 of the traced range in a parameter.
double MarkTolerance(const BranchSet& set, bool by_param);

// One figure of two panels (pk-pk x, pk-pk y) into the script: each branch stable solid and
// unstable dashed, the bifurcations marked once each (DistinctBifurcations), the measured sweeps
// under the branches. param: the continued
// parameter ("" = speed); title: over both panels ("" = none); file: the figure's output name.
void BranchFigure(const BranchSet& set, const std::string& param,
                  const std::vector<MeasuredPkPk>& measured, const std::string& title,
                  const std::string& file, ScriptBuilder* b);

}  // namespace rubid::report_internal
