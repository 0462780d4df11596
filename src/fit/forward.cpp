#include "rubid/fit/forward_impl.h"

namespace rubid {

IntegratorOptions FitIntegratorOptions() {
  IntegratorOptions o;
  o.rtol = 1e-7;
  o.atol_position = 1e-12;
  o.atol_velocity = 1e-10;
  o.max_steps_per_rev = 5000;  // a fit must not stall on a stiff corner of the bounds
  return o;
}

bool ForwardOptions::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (settle_revs < 0) return bad("settle_revs must be >= 0");
  if (samples_per_rev != 0 && samples_per_rev < 8) return bad("samples_per_rev must be 0 or >= 8");
  if (orbit_revs < 0) return bad("orbit_revs must be >= 0");
  if (!(sensitivity_limit >= 0)) return bad("sensitivity_limit must be >= 0 (0: off)");
  return integrator.IsValid(why) && features.IsValid(why);
}

template StateT<double> LinearSteadyStateT<double>(const Model&, double, double);
template SimulationStatus SimulateSweep<double>(const Model&, const FitSweep&,
                                                const ForwardOptions&, ForwardResult*);

}  // namespace rubid
