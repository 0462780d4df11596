#include "sweep_groups.h"

#include <algorithm>
#include <cmath>

#include "rubid/util/format.h"

namespace rubid::report_internal {

std::vector<Group> GroupSweeps(const FitSummary& r) {
  std::vector<Group> groups;
  for (const SweepSummary& s : r.sweeps) {
    auto it = std::find_if(groups.begin(), groups.end(), [&](const Group& g) {
      return g.file == s.file && std::abs(g.clearance_m - s.clearance_m) < 1e-9;
    });
    if (it == groups.end()) {
      groups.push_back({s.clearance_m, s.file, {}});
      it = groups.end() - 1;
    }
    it->sweeps.push_back(&s);
  }
  for (Group& g : groups) {
    std::stable_sort(g.sweeps.begin(), g.sweeps.end(), [](const SweepSummary* a, const SweepSummary* b) {
      return (a->direction == "up") > (b->direction == "up");
    });
  }
  return groups;
}

std::string GroupTitle(const Group& g) {
  std::string t = "clearance " + FormatSignificant(g.clearance_m * 1e6, 3) + " µm:";
  for (const SweepSummary* s : g.sweeps) {
    t += " " + s->name + " (" + s->direction + (s->heldout ? ", held out" : "") + ")";
  }
  return t;
}

}  // namespace rubid::report_internal
