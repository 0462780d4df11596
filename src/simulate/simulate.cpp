#include "rubid/simulate/simulate.h"

#include <algorithm>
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
  if (!(taylor_step_revs > 0 && taylor_step_revs <= 0.5)) {
    return bad("taylor_step_revs must lie in (0, 0.5]");
  }
  if (max_steps_per_rev < 10) return bad("max_steps_per_rev must be >= 10");
  if (taylor_order != 0 && !(taylor_order >= 4 && taylor_order <= 40)) {
    return bad("taylor_order must be 0 (from rtol) or lie in [4, 40]");
  }
  if (max_events_per_rev < 2) return bad("max_events_per_rev must be >= 2");
  return true;
}

int IntegratorOptions::TaylorOrder() const {
  if (taylor_order != 0) return taylor_order;
  if (!(rtol > 0 && rtol < 1)) return 12;  // invalid: Run() refuses it before any step
  // Steps grow as rtol^(-1/order), the cost of one as order^2: least per revolution near
  // order = ln(1/rtol)/2 (measured: 12 is fastest at rtol 1e-9, docs/performance.md).
  const int half = static_cast<int>(std::lround(0.275 * std::log(1.0 / rtol)));
  return std::clamp(2 * half, 8, 24);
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
