// The report's sweeps grouped as its speed figures draw them: one group per store and clearance,
// up sweeps first.
#pragma once

#include <string>
#include <vector>

#include "rubid/report/fit_summary.h"

namespace rubid::report_internal {

struct Group {
  double clearance_m = 0;
  std::string file;
  std::vector<const SweepSummary*> sweeps;
};

std::vector<Group> GroupSweeps(const FitSummary& r);
// "clearance 100 µm: d0.1mm_up (up) d0.1mm_down (down)".
std::string GroupTitle(const Group& g);

}  // namespace rubid::report_internal
