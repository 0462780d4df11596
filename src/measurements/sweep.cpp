#include "rubid/measurements/sweep.h"

namespace rubid {

std::string_view DirectionName(SweepDirection d) { return d == SweepDirection::kUp ? "up" : "down"; }

bool ParseDirection(std::string_view text, SweepDirection* d) {
  if (text == "up") *d = SweepDirection::kUp;
  else if (text == "down") *d = SweepDirection::kDown;
  else return false;
  return true;
}

const ReducedColumn* ReducedTable::Find(std::string_view name) const {
  for (const auto& c : columns)
    if (c.name == name) return &c;
  return nullptr;
}

void AddRevolutionSpans(const std::vector<int>& first_rev, const std::vector<int>& bin_revs,
                        ReducedTable* table) {
  ReducedColumn first{"first_rev", "1", "index of the bin's first revolution in revolutions/start_s",
                      true, {first_rev.begin(), first_rev.end()}};
  ReducedColumn count{"bin_revs", "1", "consecutive revolutions in the bin (n_revs of them in the DFT)",
                      true, {bin_revs.begin(), bin_revs.end()}};
  table->columns.push_back(std::move(first));
  table->columns.push_back(std::move(count));
}

}  // namespace rubid
