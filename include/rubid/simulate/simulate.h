// Forward simulation of the rubbing Jeffcott rotor, Eq. (1)-(4), exact at every contact event.
#pragma once

#include <string>
#include <vector>

#include "rubid/model/model.h"
#include "rubid/model/speed_profile.h"
#include "rubid/model/state.h"

namespace rubid {

struct IntegratorOptions {
  double rtol = 1e-10;             // relative local error tolerance of the Dormand-Prince 5(4) step
  double atol_position = 1e-15;    // absolute tolerance on x, y, m
  double atol_velocity = 1e-13;    // absolute tolerance on x', y', m/s
  double max_step_revs = 1.0 / 16; // longest step, in revolutions (keeps at most one extremum of y per step)
  long max_steps_per_rev = 200000; // budget: more steps than this in one revolution is an error
  long max_events_per_rev = 500;   // budget: more switching events than this in one revolution is an error
  bool record_events = false;      // keep every event's time and kind in SimulationStats::log
  // Constant-speed stretches of linear modes (free flight, piecewise-linear contact, inside the
  // dead band) propagate in closed form (linear_flow.h); only switching times are searched.
  // Derivatives (Jet) take it too where the mode's matrix carries none (m, c, k and, in contact,
  // Kc, mu not free); otherwise that mode integrates numerically.
  bool closed_form = true;
  // Closed-form steps only detect events: at most this long, except where the mode's event
  // functions are provably out of reach (LinearFlow::ProvenBelow): then as long as that lasts.
  double closed_form_step_revs = 1.0 / 8;
  // Constant-speed stretches outside a non-zero dead band (the shaft force k (1 - db/|r|) r is
  // not linear) propagate by Taylor series (taylor_flow.h) instead of Dormand-Prince: a step of
  // up to max_step_revs from one expansion, and the state anywhere on it for the samples and the
  // event functions. false: Dormand-Prince there too.
  bool taylor = true;
  // The series' order, 4-40; 0: from rtol, about 0.55 ln(1/rtol) rounded to even (12 at 1e-9,
  // 16 at 1e-13), where the cost per revolution (order^2 per step) is least.
  int taylor_order = 0;
  // Taylor steps that their series proves event-free may be this long, in revolutions (others
  // keep max_step_revs: the event bracketing's resolution).
  double taylor_step_revs = 1.0 / 8;
  int TaylorOrder() const;
  bool IsValid(std::string* why) const;
};

// Where the trajectory is sampled: an increasing list of times (s) inside the advanced interval.
// Samples come from quintic Hermite interpolation of each accepted step (y, y', y'' at both ends).
template <typename T>
struct SampleT {
  double t;  // requested time, s
  T theta;   // shaft angle, rad
  T x, y;    // m
  T vx, vy;  // m/s
};

struct SimulationStats {
  long steps = 0;       // accepted steps
  long rejected = 0;    // rejected steps
  long rhs = 0;         // right-hand-side evaluations
  long events = 0;      // switching events handled (contact entry/exit, dead band, slip, stick)
  long impacts = 0;     // rebound impacts
  long closed_form_steps = 0;  // of the accepted steps (events included), those in closed form
  long taylor_steps = 0;       // of the accepted steps (events included), those by Taylor series
  struct Event {
    double t;          // s
    int kind;          // EventKind, see events.h
    Mode mode_after;   // the mode it switched to
  };
  std::vector<Event> log;  // filled only with IntegratorOptions::record_events
};

struct SimulationStatus {
  bool ok = true;
  std::string message;  // on failure: what happened, at what time and speed, with which parameters
};

// Advances phase->t to t_end along the profile, appending samples at the requested times
// (those in (phase->t, t_end]; pass an empty list for none). Stats are accumulated.
// Templated on the scalar: double, or ceres::Jet for derivatives with exact event-time terms.
template <typename T>
SimulationStatus Advance(const ModelT<T>& model, const SpeedProfile& profile,
                         const IntegratorOptions& options, PhaseT<T>* phase, double t_end,
                         const std::vector<double>& sample_times, std::vector<SampleT<T>>* samples,
                         SimulationStats* stats = nullptr);

// The initial mode consistent with a state (which side of each switching surface it is on).
template <typename T>
Mode ConsistentMode(const ModelT<T>& model, const SpeedProfile& profile, double t,
                    const StateT<T>& s);

// Steady state of the linear rotor (no contact, no dead band) at constant speed omega and angle
// theta: the Jeffcott solution m e w^2 / (k - m w^2 + i c w), plus W/k along a static load.
State LinearSteadyState(const Model& model, double omega, double theta);
// Its pk-pk amplitude in x (= y), m.
double LinearSteadyPkPk(const Model& model, double omega);

// The library ships the double instantiations (src/simulate/simulate.cpp); other scalars
// (ceres::Jet) include rubid/simulate/simulate_impl.h.
extern template SimulationStatus Advance<double>(const Model&, const SpeedProfile&,
                                                 const IntegratorOptions&, Phase*, double,
                                                 const std::vector<double>&,
                                                 std::vector<SampleT<double>>*, SimulationStats*);
extern template Mode ConsistentMode<double>(const Model&, const SpeedProfile&, double,
                                            const State&);

}  // namespace rubid
