// Periodic orbits of the rubbing rotor at constant speed by shooting: Newton on the Poincare map
// at the keyphasor section (theta = 0 mod 2 pi n), its Jacobian the monodromy matrix, exact
// through every contact, impact, stick and dead-band event (Jets through the event-located
// integrator carry the implicit event-time derivatives and the saltation terms), and the
// orbit's Floquet multipliers.
#pragma once

#include <Eigen/Dense>
#include <string>

#include "rubid/model/model.h"
#include "rubid/model/state.h"
#include "rubid/simulate/simulate.h"

namespace rubid {

struct PeriodicOrbitOptions {
  int period_revs = 1;               // n: the orbit repeats after n revolutions
  // Converged when |P^n(x) - x| (velocities divided by omega, m) is below this times the orbit's
  // radius (the larger of |(x, x'/w)|, |(y, y'/w)|, m; at least 1 um): far below the integrator's
  // own error level at rtol 1e-10.
  double newton_tolerance = 1e-9;    // -
  int max_iterations = 20;           // Newton iterations (one Jet simulation of n revolutions each)
  // The map is only piecewise smooth: a Newton step is at most this fraction of the orbit's
  // radius, so that Newton stays on the orbit it starts near.
  double step_limit = 0.2;           // -
  double stability_tolerance = 1e-6; // stable when every |multiplier| <= 1 + this, -
  IntegratorOptions integrator;
  bool IsValid(std::string* why) const;
};

// One evaluation of the n-revolution map at a speed: the image of a state at theta = 0 and,
// if asked, its Jacobian (the monodromy matrix in (x, y, x', y'), SI).
struct ReturnMap {
  bool ok = false;
  std::string message;               // on failure: the integrator's message
  State image;                       // P^n(x), at theta = 2 pi n
  Eigen::Matrix4d monodromy = Eigen::Matrix4d::Identity();
  // Contacts in the n revolutions: contact entries (piecewise, Hunt-Crossley, Kelvin-Voigt) or
  // impacts (rebound). Counted only when the monodromy is asked for.
  int contacts = 0;
};

ReturnMap EvaluateReturnMap(const Model& model, double rpm, const State& x,
                            const PeriodicOrbitOptions& options, bool with_monodromy);

struct PeriodicOrbit {
  bool converged = false;
  int iterations = 0;                // Newton iterations done
  std::string message;               // why it did not converge (or the integrator's failure)
  double speed_rpm = 0.0;
  int period_revs = 1;
  State state;                       // on the orbit at the keyphasor mark (theta = 0), SI
  double residual_m = 0.0;           // final |P^n(x) - x| (velocities / omega), m
  Eigen::Matrix4d monodromy = Eigen::Matrix4d::Identity();  // over n revolutions, SI
  Eigen::Vector4cd multipliers = Eigen::Vector4cd::Zero();  // Floquet, by decreasing modulus
  double max_abs_multiplier = 0.0;
  bool stable = false;
  int contacts_per_period = 0;       // as ReturnMap::contacts, over the n revolutions
};

// The monodromy's eigenvalues, by decreasing modulus.
Eigen::Vector4cd FloquetMultipliers(const Eigen::Matrix4d& monodromy);

// Newton from a guess (a state at theta = 0) to a period-n orbit at constant speed rpm. A failing
// simulation or a Newton that does not converge gives converged = false and a message, never an
// exception.
PeriodicOrbit FindPeriodicOrbit(const Model& model, double rpm, const State& guess,
                                const PeriodicOrbitOptions& options);

// Fills the Floquet part of an orbit (multipliers, max modulus, stable) from its monodromy.
void SetFloquet(const PeriodicOrbitOptions& options, PeriodicOrbit* orbit);

}  // namespace rubid
