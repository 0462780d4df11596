// Synthetic fit data for the fit tests: a run-up simulated with known parameters, binned the way
// the reduction bins, Gaussian probe noise added to every sample, features extracted from the
// noisy samples (as the reduction does from a record).
#pragma once

#include <random>
#include <string>
#include <vector>

#include "rubid/fit/config.h"
#include "rubid/fit/fit.h"
#include "rubid/fit/fit_data.h"
#include "rubid/fit/forward.h"
#include "rubid/model/speed_profile.h"
#include "rubid/util/units.h"

namespace rubid::test {

// A fitted law's estimate of the named parameter (throws when the law has none).
inline const ParameterEstimate& Find(const LawFit& fit, const std::string& name) {
  for (const ParameterEstimate& p : fit.parameters) {
    if (p.name == name) return p;
  }
  throw std::runtime_error("no parameter " + name);
}

struct SynthSpec {
  std::string name = "synthetic";
  double rpm0 = 1400, rpm1 = 1800;  // start and end speed, rpm (rpm1 < rpm0: a run-down)
  double rate_rpm_per_s = 40;       // magnitude of the ramp rate
  double bin_rpm = 20;
  int samples_per_rev = 32;
  double noise_m = 1e-6;            // Gaussian probe noise per sample, m rms
  unsigned seed = 1;
};

// Small, fast simulation settings for tests.
inline ForwardOptions TestForward() {
  ForwardOptions f;
  f.settle_revs = 30;
  f.integrator.rtol = 1e-7;
  return f;
}

// The measured side of a synthetic sweep with marks and bins: the truth's replay, probe noise on
// every sample, the features and scatter of each bin.
inline void MeasureSynthetic(const Model& truth, const SynthSpec& spec,
                             const ForwardOptions& forward, FitSweep* sweep) {
  FitSweep& s = *sweep;
  s.measured.resize(s.bins.size());  // placeholders so the sweep is valid for the simulation
  ForwardOptions all = forward;
  all.orbit_revs = 1 << 30;  // every sample of every bin
  ForwardResult fr;
  const SimulationStatus st = SimulateSweep(truth, s, all, &fr);
  if (!st.ok) throw std::runtime_error(st.message);
  std::mt19937 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, spec.noise_m);
  for (size_t b = 0; b < fr.orbits.size(); ++b) {
    SynchronousRecord rec = fr.orbits[b];
    for (double& v : rec.x) v += noise(rng);
    for (double& v : rec.y) v += noise(rng);
    s.measured[b] = ExtractFeatures(rec, forward.features);
    s.scatter.push_back(RevolutionScatter(rec));
  }
  s.noise_m = spec.noise_m;
}

// A synthetic sweep's description: the truth's rig and clearance, the spec's sampling and bins.
inline FitSweep SyntheticSweep(const Model& truth, const SynthSpec& spec, bool down) {
  FitSweep s;
  s.name = spec.name;
  s.synthetic = true;
  s.clearance_m = truth.d;
  s.down = down;
  s.rig_m_kg = truth.m;
  s.rig_c_kg_per_s = truth.c;
  s.rig_k_N_per_m = truth.k;
  s.samples_per_rev = spec.samples_per_rev;
  s.bin_rpm = spec.bin_rpm;
  return s;
}

inline FitSweep Synthesize(const Model& truth, const SynthSpec& spec,
                           const ForwardOptions& forward = TestForward()) {
  FitSweep s = SyntheticSweep(truth, spec, spec.rpm1 < spec.rpm0);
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
  MeasureSynthetic(truth, spec, forward, &s);
  return s;
}

// A stepped sweep: holds at the given speeds, revs_per_hold revolutions each, one bin of the
// last bin_revs revolutions of every hold (constant speed: the integrator's closed form and
// Taylor series, not Dormand-Prince, as on the bundled records' holds).
inline FitSweep SynthesizeStepped(const Model& truth, const std::vector<double>& rpms,
                                  int revs_per_hold, int bin_revs, const SynthSpec& spec,
                                  const ForwardOptions& forward = TestForward()) {
  FitSweep s = SyntheticSweep(truth, spec, rpms.back() < rpms.front());
  double t = 0.0;
  s.rev_start_s.push_back(t);
  for (double rpm : rpms) {
    for (int n = 0; n < revs_per_hold; ++n) s.rev_start_s.push_back(t += 60.0 / rpm);
    std::vector<int> bin;
    const int end = static_cast<int>(s.rev_start_s.size()) - 1;  // revolutions [0, end)
    for (int r = end - bin_revs; r < end; ++r) bin.push_back(r);
    s.bins.push_back(bin);
  }
  MeasureSynthetic(truth, spec, forward, &s);
  return s;
}

// A fit config for in-memory data: given features with sigma from the noise, test-sized
// simulation.
inline FitConfig TestConfig(const std::vector<std::string>& free,
                            const std::vector<std::string>& features = {"pp_x", "pp_y"}) {
  FitConfig c = DefaultFitConfig();
  c.data = {"(in memory)"};
  c.free = free;
  c.features.clear();
  for (const std::string& f : features) {
    FeatureSetting s;
    s.name = f;
    s.sigma_auto = true;
    s.floor = DefaultSigmaFloor(f);  // 0.5 um, 1 deg
    c.features.push_back(s);
  }
  c.forward = TestForward();
  c.starts = 2;
  c.threads = 2;
  return c;
}

// A sweep synthesized from rpm0 to rpm1 (the rest of SynthSpec as it is).
inline FitSweep SynthesizeBetween(const Model& truth, double rpm0, double rpm1) {
  SynthSpec spec;
  spec.rpm0 = rpm0;
  spec.rpm1 = rpm1;
  return Synthesize(truth, spec);
}

// The chaotic stretch: rubbing at 0.1 mm with a 10 um bearing clearance, 1500 -> 1640 rpm at
// 35 rpm/s (sensitivities grow ~e^0.4 per revolution). Sets truth->db.
inline FitSweep ChaoticStretch(Model* truth) {
  truth->db = 10e-6;
  SynthSpec spec;
  spec.rpm0 = 1500;
  spec.rpm1 = 1640;
  spec.rate_rpm_per_s = 35;
  return Synthesize(*truth, spec);
}

// The round-trip test's run-down fit (FitRoundTrip.PiecewiseRunDownRecoversEBetaKcMu): e, beta,
// Kc, mu free from starts off the truth (e 20 % low, beta 0.25 rad off, Kc a factor 2 low, mu
// doubled), pk-pk and 1X phases, 2 starts.
inline FitConfig RunDownConfig() {
  FitConfig config = TestConfig({"e", "beta", "Kc", "mu"}, {"pp_x", "pp_y", "phase_1x_x", "phase_1x_y"});
  config.parameters["e"].value = 29e-6;
  config.parameters["beta"].value = 0.15;
  config.parameters["Kc"].value = 3.5e7;
  config.parameters["mu"].value = 0.2;
  config.starts = 2;
  return config;
}

}  // namespace rubid::test
