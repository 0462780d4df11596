#include "rubid/simulate/simulate.h"

#include <cmath>
#include <complex>

#include "rubid/simulate/simulate_impl.h"

namespace rubid {

bool IntegratorOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(rtol > 1e-15 && rtol < 1e-2)) return bad("rtol must lie in (1e-15, 1e-2)");
  if (!(atol_position > 0) || !(atol_velocity > 0)) return bad("atol must be > 0");
  if (!(max_step_revs > 0 && max_step_revs <= 0.5)) return bad("max_step_revs must lie in (0, 0.5]");
  if (max_steps_per_rev < 10) return bad("max_steps_per_rev must be >= 10");
  if (max_events_per_rev < 2) return bad("max_events_per_rev must be >= 2");
  return true;
}

const char* EventName(EventKind kind) {
  switch (kind) {
    case EventKind::kContact: return "contact";
    case EventKind::kDeadband: return "deadband";
    case EventKind::kSlip: return "slip";
    case EventKind::kRelease: return "release";
    case EventKind::kSeparate: return "separate";
  }
  return "unknown";
}

State LinearSteadyState(const Model& p, double omega, double theta) {
  // z = x + i y = m e w^2 e^{i(theta + beta)} / (k - m w^2 + i c w): Jeffcott's solution.
  const std::complex<double> z = p.m * p.e * omega * omega * std::polar(1.0, theta + p.beta) /
                                 std::complex<double>(p.k - p.m * omega * omega, p.c * omega);
  const std::complex<double> v = std::complex<double>(0, omega) * z;
  if (p.W != 0.0) {  // the static load's deflection W/k (exact without a dead band)
    const std::complex<double> c = std::polar(p.W / p.k, p.W_angle);
    return State{z.real() + c.real(), z.imag() + c.imag(), v.real(), v.imag()};
  }
  return State{z.real(), z.imag(), v.real(), v.imag()};
}

double LinearSteadyPkPk(const Model& p, double omega) {
  return 2.0 * p.m * p.e * omega * omega /
         std::hypot(p.k - p.m * omega * omega, p.c * omega);
}

template SimulationStatus Advance<double>(const Model&, const SpeedProfile&,
                                          const IntegratorOptions&, Phase*, double,
                                          const std::vector<double>&, std::vector<SampleT<double>>*,
                                          SimulationStats*);
template Mode ConsistentMode<double>(const Model&, const SpeedProfile&, double, const State&);

}  // namespace rubid
