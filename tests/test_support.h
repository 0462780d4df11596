// Small helpers shared by the simulator tests: constant-speed runs and sampled pk-pk.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "rubid/simulate/simulate.h"
#include "rubid/util/units.h"

namespace rubid::test {

struct Run {
  SimulationStatus status;
  SimulationStats stats;
  Phase end;
  std::vector<double> t, x, y, vx, vy;
};

// Runs settle + measure revolutions at constant speed from the given state, sampling the
// measured revolutions spr times each (shaft-synchronous).
inline Run RunConstant(const Model& model, double rpm, const State& s0, int settle, int measure,
                       int spr, IntegratorOptions opt = {}) {
  Run run;
  const SpeedProfile profile = SpeedProfile::Constant(rpm);
  const double period = 60.0 / rpm;
  run.end.s = s0;
  run.end.mode = ConsistentMode(model, profile, 0.0, s0);
  std::vector<double> times;
  for (long i = 0; i < static_cast<long>(measure) * spr; ++i) {
    times.push_back((settle + static_cast<double>(i) / spr) * period);
  }
  std::vector<SampleT<double>> samples;
  run.status = Advance(model, profile, opt, &run.end, (settle + measure) * period, times, &samples,
                       &run.stats);
  for (const auto& s : samples) {
    run.t.push_back(s.t);
    run.x.push_back(s.x);
    run.y.push_back(s.y);
    run.vx.push_back(s.vx);
    run.vy.push_back(s.vy);
  }
  return run;
}

// max - min, each refined by the parabola through the extreme sample and its neighbours.
inline double PkPk(const std::vector<double>& v) {
  auto refine = [&](size_t i) {
    if (i == 0 || i + 1 >= v.size()) return v[i];
    const double a = v[i - 1], b = v[i], c = v[i + 1];
    const double den = a - 2 * b + c;
    return den != 0 ? b - 0.125 * (c - a) * (c - a) / den : b;
  };
  const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
  return refine(mx - v.begin()) - refine(mn - v.begin());
}

}  // namespace rubid::test
