// The rotor's state and the discrete mode the event-located integrator carries.
#pragma once

namespace rubid {

// Continuous state: shaft centre and its velocity, m and m/s.
template <typename T>
struct StateT {
  T x{0.0}, y{0.0}, vx{0.0}, vy{0.0};
};

// Discrete mode. It changes only at located events, never by testing a sign mid-step, so that a
// trajectory lying on a switching surface does not chatter.
struct Mode {
  bool contact = false;          // piecewise / Hunt-Crossley / Kelvin-Voigt: y > d
  bool separated = false;        // Hunt-Crossley, Kelvin-Voigt: in y > d but the damped force
                                 // would pull (N = 0)
  bool stuck = false;            // rebound: resting on the stop (y = d, y' = 0)
  bool outside_deadband = true;  // |r| > db (ignored when db = 0)
  int slip_sign = -1;            // sign of the slip velocity x' - omega Rs while rubbing
};

// Time, state and mode together: what carries from one speed step of a sweep to the next.
template <typename T>
struct PhaseT {
  T t{0.0};
  StateT<T> s;
  Mode mode;
  double h = 0.0;  // step size the integrator proposes next, s (0: let it choose)
};

using State = StateT<double>;
using Phase = PhaseT<double>;

}  // namespace rubid
