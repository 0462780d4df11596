// The bifurcation diagram of `rubid branch`: pk-pk x and y against speed (or the continued
// parameter) per branch, stable solid and unstable dashed, the bifurcations marked; drawn by
// gnuplot's SVG terminal like the report's figures.
#pragma once

#include <string>

#include "rubid/bifurcation/continuation.h"
#include "rubid/report/plots.h"

namespace rubid {

// One figure (PlotFile::svg holds the SVG). param: the continued parameter's name ("" = speed).
// Fails when gnuplot is missing or fails (its message included) or the set has no branch.
bool PlotBranches(const BranchSet& set, const std::string& param, const PlotOptions& options,
                  PlotFile* figure, std::string* error);

}  // namespace rubid
