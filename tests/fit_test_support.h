// Synthetic fit data for the fit tests: a run-up simulated with known parameters, binned the way
// the reduction bins, its features perturbed by Gaussian probe noise.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "rubid/fit/config.h"
#include "rubid/fit/fit_data.h"
#include "rubid/fit/forward.h"
#include "rubid/simulate/speed_profile.h"
#include "rubid/util/units.h"

namespace rubid::test {

struct SynthSpec {
  std::string name = "synthetic";
  double rpm0 = 1400, rpm1 = 1800;  // start and end speed, rpm (rpm1 < rpm0: a run-down)
  double rate_rpm_per_s = 40;       // magnitude of the ramp rate
  double bin_rpm = 20;
  int samples_per_rev = 32;
  double noise_pp_m = 1e-6;         // Gaussian noise on amplitudes (pk-pk, 1X), m
  double noise_phase_deg = 0.5;     // Gaussian noise on phases, deg
  unsigned seed = 1;
};

// Small, fast simulation settings for tests.
inline ForwardOptions TestForward() {
  ForwardOptions f;
  f.settle_revs = 30;
  f.integrator.rtol = 1e-7;
  return f;
}

inline FitSweep Synthesize(const Model& truth, const SynthSpec& spec,
                           const ForwardOptions& forward = TestForward()) {
  FitSweep s;
  s.name = spec.name;
  s.synthetic = true;
  s.clearance_m = truth.d;
  s.down = spec.rpm1 < spec.rpm0;
  s.rig_m_kg = truth.m;
  s.rig_c_kg_per_s = truth.c;
  s.rig_k_N_per_m = truth.k;
  s.samples_per_rev = spec.samples_per_rev;
  s.bin_rpm = spec.bin_rpm;
  const double duration = std::abs(spec.rpm1 - spec.rpm0) / spec.rate_rpm_per_s;
  const SpeedProfile ramp = SpeedProfile::Ramp(
      spec.rpm0, s.down ? -spec.rate_rpm_per_s : spec.rate_rpm_per_s, duration);
  for (int n = 0;; ++n) {
    const double t = ramp.TimeAtAngle(2 * kPi * n);
    if (t > duration) break;
    s.rev_start_s.push_back(t);
  }
  BinningOptions b;
  b.bin_rpm = spec.bin_rpm;
  b.down = s.down;
  s.bins = BinLikeReduction(s.rev_start_s, {}, b);
  s.measured.resize(s.bins.size());  // placeholders so the sweep is valid for the simulation
  ForwardResult fr;
  const SimulationStatus st = SimulateSweep(truth, s, forward, &fr);
  if (!st.ok) throw std::runtime_error(st.message);
  std::vector<Features> clean = fr.features;
  std::mt19937 rng(spec.seed);
  std::normal_distribution<double> amp(0.0, spec.noise_pp_m), ph(0.0, spec.noise_phase_deg);
  for (Features& f : clean) {
    for (double* v : {&f.pp_x, &f.pp_y, &f.amp_1x_x, &f.amp_1x_y, &f.amp_2x_x, &f.amp_2x_y}) *v += amp(rng);
    for (double* v : {&f.phase_1x_x, &f.phase_1x_y}) *v = std::fmod(*v + ph(rng) + 360.0, 360.0);
  }
  s.measured = clean;
  s.noise_m = spec.noise_pp_m / std::sqrt(2.0);  // so that sigma "auto" for pk-pk is noise_pp_m
  return s;
}

// A fit config for in-memory data: given features, test-sized simulation.
inline FitConfig TestConfig(const std::vector<std::string>& free,
                            const std::vector<std::string>& features = {"pp_x", "pp_y"}) {
  FitConfig c = DefaultFitConfig();
  c.data = {"(in memory)"};
  c.free = free;
  c.features.clear();
  for (const std::string& f : features) {
    FeatureSetting s;
    s.name = f;
    s.sigma_auto = f.rfind("phase", 0) != 0;
    s.sigma = 0.5;  // deg, for phases (= the synthetic phase noise)
    s.floor = 0.0;
    c.features.push_back(s);
  }
  c.forward = TestForward();
  c.starts = 2;
  c.threads = 2;
  return c;
}

}  // namespace rubid::test
