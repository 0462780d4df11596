// The bifurcation diagram's drawing, shared by `rubid branch --svg` (branch_plot.h) and the
// report's diagram of the best law (bifurcation_plots.h).
#pragma once

#include <string>
#include <vector>

#include "gnuplot_run.h"
#include "rubid/bifurcation/continuation.h"

namespace rubid::report_internal {

// A measured sweep's pk-pk drawn over the branches (markers: filled up, open down).
struct MeasuredPkPk {
  std::string label;
  bool down = false;
  std::vector<double> speed_rpm, pp_x_um, pp_y_um;
};

// One figure of two panels (pk-pk x, pk-pk y) into the script: each branch stable solid and
// unstable dashed, the bifurcations marked, the measured sweeps on top. param: the continued
// parameter ("" = speed); title: over both panels ("" = none); file: the figure's output name.
void BranchFigure(const BranchSet& set, const std::string& param,
                  const std::vector<MeasuredPkPk>& measured, const std::string& title,
                  const std::string& file, ScriptBuilder* b);

}  // namespace rubid::report_internal
