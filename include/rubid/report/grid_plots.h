// Figures of many runs side by side (a study, rubid/study/report.h): a colour map of one value
// over a grid of two parameters, each cell a filled box as the motion map draws them, and a
// scatter of estimates against their truths.
#pragma once

#include <string>
#include <vector>

#include "rubid/report/plots.h"

namespace rubid {

struct ColourMapFigure {
  std::string name;                 // file name, "map-1.svg"
  std::string title, caption;
  std::string x_label, y_label;     // with units: "K_c, × k", "mu, -"
  std::string value_label;          // the colour's quantity with its unit: "peak pk-pk x up, µm"
  std::vector<double> x, y;         // the grid's distinct values, ascending, in those units
  // values[iy * x.size() + ix]; NaN: no value (a failed task), drawn grey.
  std::vector<double> values;
  // Non-empty: the values are classes 0..n-1 with these names, on a stepped palette; otherwise
  // a continuous palette over the values' range.
  std::vector<std::string> categories;
  bool log_x = false, log_y = false;  // cells' edges half-way in log (axes with ratio steps)
  bool labels = true;               // each cell's value written in it (small grids only)
};

struct ScatterFigure {
  std::string name, title, caption;
  std::string x_label, y_label;     // with units
  std::vector<double> x, y;
  std::vector<int> group;           // per point: an index into group_names (its colour)
  std::vector<std::string> group_names;
  bool diagonal = true;             // the line y = x (estimate = truth)
  bool log = false;                 // both axes logarithmic (positive values spanning decades)
};

// Draws every figure in one gnuplot run into figures (PlotKind::kColourMap, kScatter), maps
// first. Fails when gnuplot is missing or fails, or a figure's sizes disagree.
bool DrawGridFigures(const std::vector<ColourMapFigure>& maps,
                     const std::vector<ScatterFigure>& scatters, const PlotOptions& options,
                     std::vector<PlotFile>* figures, std::string* error);

}  // namespace rubid
