#include "rubid/simulate/sweep.h"
#include "rubid/simulate/sweep_impl.h"

#include <cmath>

namespace rubid {

bool SweepOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (settle_revs < 0) return bad("settle_revs must be >= 0");
  if (measure_revs < 1) return bad("measure_revs must be >= 1");
  if (samples_per_rev < 8) return bad("samples_per_rev must be >= 8");
  if (!(bin_rpm > 0)) return bad("bin_rpm must be > 0");
  return integrator.IsValid(why) && features.IsValid(why);
}

RevolutionBins BinRevolutions(const std::vector<double>& marks, double bin_rpm, int min_revs) {
  RevolutionBins bins;
  bins.rev_start_s = marks;
  const int n = static_cast<int>(marks.size()) - 1;
  int start = 0;
  long current = 0;
  for (int i = 0; i <= n; ++i) {
    const long bin = i < n ? std::lround(60.0 / (marks[i + 1] - marks[i]) / bin_rpm) : -1;
    if (i == 0) current = bin;
    if (bin != current) {
      if (i - start >= min_revs) {
        bins.first.push_back(start);
        bins.count.push_back(i - start);
      }
      start = i;
      current = bin;
    }
  }
  return bins;
}

SimulationStatus ContinuousSweep(const Model& model, const SpeedProfile& profile, double t_end,
                                 StartState start, int settle_revs, const SweepOptions& options,
                                 std::vector<SweepPoint>* points, SimulationStats* stats) {
  std::vector<double> marks;
  for (int n = 0;; ++n) {
    const double t = profile.TimeAtAngle(2 * kPi * n);
    if (t > t_end) break;
    marks.push_back(t);
  }
  if (marks.size() < 2) return {false, "continuous sweep: shorter than one revolution"};
  const RevolutionBins bins = BinRevolutions(marks, options.bin_rpm, 3);
  return RunBins(model, profile, bins, start, settle_revs, options, points, stats);
}

template SimulationStatus SteppedSweep<double>(const Model&, const std::vector<double>&,
                                               const SweepOptions&, Phase*,
                                               std::vector<SweepPoint>*, SimulationStats*);
template SimulationStatus SampleRevolutions<double>(const Model&, const SpeedProfile&,
                                                    const IntegratorOptions&, Phase*, int, int, int,
                                                    SynchronousRecord*, SimulationStats*, Extrema*);
template SimulationStatus Settle<double>(const Model&, double, StartState, int,
                                         const IntegratorOptions&, Phase*, SimulationStats*);
template SimulationStatus Replay<double>(const Model&, const RevolutionBins&, StartState, int,
                                         const SweepOptions&, std::vector<SweepPoint>*,
                                         SimulationStats*);

}  // namespace rubid
