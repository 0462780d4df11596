#include "rubid/bifurcation/periodic_orbit.h"

#include <ceres/jet.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "rubid/simulate/events.h"
#include "rubid/simulate/simulate_impl.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

using Jet4 = ceres::Jet<double, 4>;

Eigen::Vector4d AsVector(const State& s) { return {s.x, s.y, s.vx, s.vy}; }
State AsState(const Eigen::Vector4d& v) { return {v[0], v[1], v[2], v[3]}; }

// Velocities divided by omega: the map's four components as lengths (m).
Eigen::Vector4d Lengths(const Eigen::Vector4d& v, double w) {
  return {v[0], v[1], v[2] / w, v[3] / w};
}

double OrbitRadius(const State& s, double w) {
  return std::max({std::hypot(s.x, s.vx / w), std::hypot(s.y, s.vy / w), 1e-6});
}

int CountContacts(const Model& model, const SimulationStats& stats) {
  if (model.law == ContactLaw::kRebound) return static_cast<int>(stats.impacts);
  int n = 0;
  for (const SimulationStats::Event& e : stats.log) {
    if (e.kind == static_cast<int>(EventKind::kContact) && e.mode_after.contact) ++n;
  }
  return n;
}

}  // namespace

bool PeriodicOrbitOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (period_revs < 1) return fail("period_revs " + std::to_string(period_revs) + ": must be >= 1");
  if (!(newton_tolerance > 0 && newton_tolerance < 1))
    return fail("newton_tolerance must be in (0, 1)");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(step_limit > 0)) return fail("step_limit must be > 0");
  if (!(stability_tolerance >= 0)) return fail("stability_tolerance must be >= 0");
  return integrator.IsValid(why);
}

ReturnMap EvaluateReturnMap(const Model& model, double rpm, const State& x,
                            const PeriodicOrbitOptions& options, bool with_monodromy) {
  ReturnMap r;
  const SpeedProfile hold = SpeedProfile::Constant(rpm);
  const double t_end = options.period_revs * 60.0 / rpm;
  if (!with_monodromy) {
    Phase ph;
    ph.s = x;
    ph.mode = ConsistentMode(model, hold, 0.0, ph.s);
    const SimulationStatus st = Advance(model, hold, options.integrator, &ph, t_end, {},
                                        static_cast<std::vector<SampleT<double>>*>(nullptr));
    r.ok = st.ok;
    r.message = st.message;
    r.image = ph.s;
    return r;
  }
  const ModelT<Jet4> mj = CastModel<Jet4>(model, [](double v) { return Jet4(v); });
  PhaseT<Jet4> ph;
  ph.s.x = Jet4(x.x, 0);
  ph.s.y = Jet4(x.y, 1);
  ph.s.vx = Jet4(x.vx, 2);
  ph.s.vy = Jet4(x.vy, 3);
  ph.mode = ConsistentMode(mj, hold, 0.0, ph.s);
  IntegratorOptions integ = options.integrator;
  integ.record_events = model.law != ContactLaw::kRebound;
  SimulationStats stats;
  const SimulationStatus st = Advance(mj, hold, integ, &ph, t_end, {},
                                      static_cast<std::vector<SampleT<Jet4>>*>(nullptr), &stats);
  r.ok = st.ok;
  r.message = st.message;
  const Jet4* p[4] = {&ph.s.x, &ph.s.y, &ph.s.vx, &ph.s.vy};
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) r.monodromy(i, j) = p[i]->v[j];
  }
  r.image = {p[0]->a, p[1]->a, p[2]->a, p[3]->a};
  r.contacts = CountContacts(model, stats);
  if (r.ok && !(r.monodromy.allFinite() && AsVector(r.image).allFinite())) {
    r.ok = false;
    r.message = "the return map at " + std::to_string(rpm) + " rpm is not finite";
  }
  return r;
}

Eigen::Vector4cd FloquetMultipliers(const Eigen::Matrix4d& monodromy) {
  Eigen::Vector4cd mu = monodromy.eigenvalues();
  std::sort(mu.data(), mu.data() + 4, [](const std::complex<double>& a,
                                         const std::complex<double>& b) {
    return std::abs(a) != std::abs(b) ? std::abs(a) > std::abs(b) : a.imag() > b.imag();
  });
  return mu;
}

void SetFloquet(const PeriodicOrbitOptions& options, PeriodicOrbit* orbit) {
  orbit->multipliers = FloquetMultipliers(orbit->monodromy);
  orbit->max_abs_multiplier = std::abs(orbit->multipliers[0]);
  orbit->stable = orbit->max_abs_multiplier <= 1.0 + options.stability_tolerance;
}

PeriodicOrbit FindPeriodicOrbit(const Model& model, double rpm, const State& guess,
                                const PeriodicOrbitOptions& options) {
  PeriodicOrbit orb;
  orb.speed_rpm = rpm;
  orb.period_revs = options.period_revs;
  orb.state = guess;
  std::string why;
  if (!options.IsValid(&why) || !model.IsValid(&why)) {
    orb.message = why;
    return orb;
  }
  if (!(std::isfinite(rpm) && rpm > 0)) {
    orb.message = "speed " + std::to_string(rpm) + " rpm: must be finite and > 0";
    return orb;
  }
  const double w = RpmToRadPerSec(rpm);
  Eigen::Vector4d x = AsVector(guess);
  for (orb.iterations = 0; orb.iterations < options.max_iterations; ++orb.iterations) {
    const ReturnMap map = EvaluateReturnMap(model, rpm, AsState(x), options, true);
    if (!map.ok) {
      orb.message = map.message;
      return orb;
    }
    const Eigen::Vector4d F = AsVector(map.image) - x;
    // The image's radius too: from a guess far inside the orbit (rest) Newton may still step out.
    const double radius = std::max(OrbitRadius(AsState(x), w), OrbitRadius(map.image, w));
    orb.state = AsState(x);
    orb.monodromy = map.monodromy;
    orb.contacts_per_period = map.contacts;
    orb.residual_m = Lengths(F, w).cwiseAbs().maxCoeff();
    if (orb.residual_m <= options.newton_tolerance * radius) {
      orb.converged = true;
      SetFloquet(options, &orb);
      return orb;
    }
    Eigen::Vector4d dx = (map.monodromy - Eigen::Matrix4d::Identity()).fullPivLu().solve(-F);
    if (!dx.allFinite()) {
      orb.message = "singular Newton step (a multiplier at +1)";
      return orb;
    }
    const double step = Lengths(dx, w).cwiseAbs().maxCoeff();
    if (step > options.step_limit * radius) dx *= options.step_limit * radius / step;
    x += dx;
  }
  orb.message = "Newton did not converge in " + std::to_string(options.max_iterations) +
                " iterations (residual " + std::to_string(orb.residual_m * 1e6) + " um)";
  SetFloquet(options, &orb);
  return orb;
}

}  // namespace rubid
