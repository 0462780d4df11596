// The parts of a study's report (report.cpp puts them together): the sweep maps here, from
// report_maps.cpp.
#pragma once

#include <string>
#include <vector>

#include "rubid/report/grid_plots.h"
#include "rubid/study/results.h"

namespace rubid::study_internal {

// The design axes named in the task labels ("Kc=500k mu=0.1": Kc, mu), Sobol points, seeds and
// laws left out.
std::vector<std::string> LabelAxes(const StudyResults& r);

// One map column's values per task (NaN where none), with its label (unit in it) and, for a
// class column, the classes' names. False with error on a column that is neither in the file
// nor derivable (the message lists the derived names).
struct MapValues {
  std::string name, label;
  std::vector<double> values;
  std::vector<std::string> categories;
};
bool MapColumn(const StudyResults& r, const std::string& name, MapValues* out, std::string* error);
std::vector<std::string> DefaultMapColumns(const StudyResults& r);

// The colour maps of the columns over the two grid axes (the first axis up, the second across,
// in user units); a note instead (maps empty) when the study is not a grid of two parameters.
bool SweepMaps(const StudyResults& r, const std::vector<std::string>& columns, double shaft_k,
               std::vector<ColourMapFigure>* maps, std::string* note, std::string* error);

}  // namespace rubid::study_internal
