// The event-located integrator behind Advance() and SampleRevolutions(): Eq. (1)-(2) in each
// mode, by Dormand-Prince 5(4), in closed form (linear_flow.h) or, outside the dead band at
// constant speed, by Taylor series (taylor_flow.h), exactly across every switching
// event (events.h). EventLocatedIntegrator::Run() is a loop over named steps:
//   handle a pending event -> choose the flow -> propose a step -> prove it event-free ->
//   take it -> locate an event on it -> step to the event, or accept the whole step.
// The model, speed profile and options stay apart from what changes (IntegratorWorkspace).
#pragma once

#include <algorithm>
#include <cmath>
#include <deque>
#include <sstream>
#include <string_view>
#include <string>
#include <type_traits>
#include <vector>

#include "rubid/model/scalar.h"
#include "rubid/simulate/dopri5.h"
#include "rubid/simulate/event_search_impl.h"
#include "rubid/simulate/events.h"
#include "rubid/simulate/linear_flow.h"
#include "rubid/simulate/simulate.h"
#include "rubid/simulate/taylor_flow.h"
#include "rubid/util/units.h"

namespace rubid {
namespace detail {

inline bool SameMode(const Mode& a, const Mode& b) {
  return a.contact == b.contact && a.separated == b.separated && a.stuck == b.stuck &&
         a.outside_deadband == b.outside_deadband && a.slip_sign == b.slip_sign;
}

template <typename T>
State ValueState(const StateT<T>& a) {
  return State{ValueOf(a.x), ValueOf(a.y), ValueOf(a.vx), ValueOf(a.vy)};
}

inline void AddStats(const SimulationStats& from, SimulationStats* to) {
  to->steps += from.steps;
  to->rejected += from.rejected;
  to->rhs += from.rhs;
  to->events += from.events;
  to->impacts += from.impacts;
  to->closed_form_steps += from.closed_form_steps;
  to->taylor_steps += from.taylor_steps;
  to->log.insert(to->log.end(), from.log.begin(), from.log.end());
}

// "simulation failed at t, speed (law, every parameter that acts in it with its unit): why".
inline std::string FailureMessage(const Model& p, const SpeedProfile& profile, double t,
                                  const std::string& why) {
  std::ostringstream os;
  os.precision(6);
  os << "simulation failed at t = " << t << " s, " << profile.Omega(t) * 60 / (2 * kPi)
     << " rpm (law " << LawName(p.law);
  Model named = p;
  for (const std::string& name : ParameterNames()) {
    if (!LawHasParameter(p.law, name)) continue;
    const std::string_view unit = ParameterUnit(name);
    os << ", " << name << " = " << *FindParameter(named, name) << (unit == "-" ? "" : " ")
       << (unit == "-" ? std::string_view() : unit);
  }
  os << "): " << why;
  return os.str();
}

// A mode's closed-form flow: the mode fixes the matrix A, the speed only the forcing.
struct CachedFlow {
  Mode mode;
  bool ok;       // Build() succeeded: the mode is linear
  double omega;  // the speed of the last SetSpeed(), rad/s (-1: none yet)
  LinearFlow flow;
};

// What carries from one step of Run() to the next.
template <typename T>
struct IntegratorWorkspace {
  T t;
  StateT<T> s;
  StateT<T> f;  // the rate at (t, s) in `mode`: the first stage of the next step
  Mode mode;
  double h = 0;  // the step controller's proposal for the next step, s
  double theta_start = 0;  // shaft angle where the call started (the budgets count from there)
  // Closed-form steps have a fixed length; after a grazing rejection this caps it until a step
  // is taken.
  double grazing_cap = HUGE_VAL;
  // A proof (ProvenBelow) that ended short: its next chunk failed. The step that continues from
  // there starts on that chunk, so asking again would fail again.
  bool proof_ended_short = false;
  long zero_time_events = 0;  // events handled in a row without time advancing
  // One per mode seen; a deque, so that the pointers into it (continued, a step's flow) stay
  // valid however many modes a run meets.
  std::deque<CachedFlow> flows;
  // The flow whose last accepted step (of length continued_tau) ended at the current state.
  LinearFlow* continued = nullptr;
  double continued_tau = 0;
  TaylorFlow<T> series;  // the Taylor expansion at the current step's start
  std::vector<double>::const_iterator next_sample;
  SimulationStats stats;  // of this call: added to the caller's at the end
};

// One pass of Run(): the step proposed from the current state, and where it ended.
template <typename T>
struct StepAttempt {
  double t0 = 0;     // the start's time, s (plain: derivatives are reset after each event)
  double omega = 0;  // shaft speed there, rad/s
  State s0, f0;      // the start's state and rate, in double (the event tests)
  LinearFlow* previous_flow = nullptr;  // the workspace's `continued` when the pass began
  LinearFlow* flow = nullptr;  // the closed form of this mode and speed; null: numerical
  bool taylor = false;         // no closed form: the workspace's Taylor series, not Dormand-Prince
  bool continues = false;      // flow picks up where previous_flow's last step ended
  double h_controller = 0;     // the controller's proposal, kept across closed-form steps
  double h = 0;                // this step's length, s
  double t_stop = 0;           // the next knot of the profile, or t_end
  bool lands = false;          // the step ends on t_stop
  bool proven = false;         // ProvenBelow: no event function reaches its surface on the step
  StepResult<T> end;           // state and rate at t0 + h
};

// The first event on an accepted step.
struct EventHit {
  double u = 2.0;  // its time as a fraction of the step; > 1: none
  EventKind kind = EventKind::kContact;
  bool grazing = false;  // some event function could not be decided (a touching approach)
};

// An event function's crossing on a step, in step fractions: h(a) <= 0 < h(b).
struct EventBracket {
  double a = -1, b = -1;  // b < 0: no crossing
  double h0 = 0, h1 = 0;  // h at the start (0 on the surface) and at the end
};

// AdvanceTo() as an object: the inputs by reference, the loop state in ws_.
template <typename T, typename Sink>
class EventLocatedIntegrator {
 public:
  EventLocatedIntegrator(const ModelT<T>& model, const SpeedProfile& profile,
                         const IntegratorOptions& opt, double t_end,
                         const std::vector<double>& sample_times, Sink* samples,
                         SimulationStats* stats_out)
      : model_(model),
        value_(CastModel<double>(model, [](const T& v) { return ValueOf(v); })),
        profile_(profile),
        opt_(opt),
        t_end_(t_end),
        sample_times_(sample_times),
        samples_(samples),
        stats_out_(stats_out),
        taylor_order_(opt.TaylorOrder()) {}

  SimulationStatus Run(PhaseT<T>* phase);

 private:
  // The steps of Run(), in order.
  void Start(const PhaseT<T>& phase);
  StepAttempt<T> BeginStep();
  bool WithinBudgets(const StepAttempt<T>& step, std::string* why) const;
  bool HandlePendingEvent(const StepAttempt<T>& step, bool* handled);
  void ChooseFlow(StepAttempt<T>* step);
  void ChooseSeries(StepAttempt<T>* step, bool constant_speed);
  bool ProposeStep(StepAttempt<T>* step) const;
  void ProveEventFree(StepAttempt<T>* step);
  void TakeStep(StepAttempt<T>* step);
  bool ShrinkAfterError(const StepAttempt<T>& step);
  EventHit LocateEvent(const StepAttempt<T>& step);
  bool ShrinkForGrazing(const StepAttempt<T>& step);
  void StepToEvent(const StepAttempt<T>& step, const EventHit& hit);
  void AcceptStep(const StepAttempt<T>& step);
  SimulationStatus Finish(PhaseT<T>* phase);
  SimulationStatus Fail(const std::string& why, double t);

  // What the steps share.
  CachedFlow& FlowOf(const Mode& mode);
  bool ReachesStop(const StepAttempt<T>& step, double tau) const;
  double EventFreeSpan(const StepAttempt<T>& step) const;
  bool SeriesEventFree(const StepAttempt<T>& step) const;
  StateT<T> ExactAt(const StepAttempt<T>& step, double tau) const;
  EventBracket BracketEvent(EventKind kind, const StepAttempt<T>& step, const State& s1,
                            const State& f1, bool* grazing);
  double RefineEvent(EventKind kind, const StepAttempt<T>& step, const EventBracket& bracket);
  double EventAlongStep(EventKind kind, const StepAttempt<T>& step, double u);
  double EventOnFlow(EventKind kind, const StepAttempt<T>& step, double u, double* rate) const;
  void ReachEvent(const StepAttempt<T>& step, const EventHit& hit, T* te, StateT<T>* se);
  void SwitchMode(EventKind kind, double t_log);
  void UpdateRate();
  void EmitSamples(double t_lim, const T& ta, const StateT<T>& sa, const StateT<T>& fa,
                   const T& tb, const StateT<T>& sb, const StateT<T>& fb,
                   const LinearFlow* exact, const TaylorFlow<T>* series);

  const ModelT<T>& model_;
  const Model value_;  // the model's values: event tests, closed-form flows
  const SpeedProfile& profile_;
  const IntegratorOptions& opt_;
  const double t_end_;
  const std::vector<double>& sample_times_;
  Sink* const samples_;  // none if null
  SimulationStats* const stats_out_;
  const int taylor_order_;
  IntegratorWorkspace<T> ws_;
};

template <typename T, typename Sink>
SimulationStatus EventLocatedIntegrator<T, Sink>::Run(PhaseT<T>* phase) {
  std::string why;
  if (!value_.IsValid(&why)) return Fail(why, ValueOf(phase->t));
  if (!opt_.IsValid(&why)) return Fail(why, ValueOf(phase->t));
  Start(*phase);
  while (ValueOf(ws_.t) < t_end_) {
    StepAttempt<T> step = BeginStep();
    if (!WithinBudgets(step, &why)) return Fail(why, step.t0);
    bool handled = false;
    if (!HandlePendingEvent(step, &handled)) {
      return Fail("events repeat without time advancing", step.t0);
    }
    if (handled) continue;
    ChooseFlow(&step);
    if (!ProposeStep(&step)) return Fail("step size underflow", step.t0);
    ProveEventFree(&step);
    TakeStep(&step);
    if (!(step.end.error <= 1.0)) {
      if (!ShrinkAfterError(step)) return Fail("step size underflow", step.t0);
      continue;
    }
    const EventHit hit = LocateEvent(step);
    if (hit.grazing && hit.u > 1.0) {
      if (!ShrinkForGrazing(step)) return Fail("cannot resolve a grazing contact", step.t0);
      continue;
    }
    if (hit.u <= 1.0) {
      StepToEvent(step, hit);
    } else {
      AcceptStep(step);
    }
  }
  return Finish(phase);
}

template <typename T, typename Sink>
void EventLocatedIntegrator<T, Sink>::Start(const PhaseT<T>& phase) {
  ws_.t = phase.t;
  ws_.s = phase.s;
  ws_.mode = phase.mode;
  ws_.h = phase.h;
  const double t_start = ValueOf(ws_.t);
  ws_.theta_start = profile_.Theta(t_start);
  // Samples from t_start on, with a rounding allowance (a sample requested exactly at the start).
  ws_.next_sample = std::lower_bound(sample_times_.begin(), sample_times_.end(),
                                     t_start - 1e-13 * std::max(1.0, std::abs(t_start)));
  UpdateRate();
}

template <typename T, typename Sink>
StepAttempt<T> EventLocatedIntegrator<T, Sink>::BeginStep() {
  StepAttempt<T> step;
  step.previous_flow = ws_.continued;  // valid for this pass only
  ws_.continued = nullptr;
  step.t0 = ValueOf(ws_.t);
  step.omega = profile_.Omega(step.t0);
  step.s0 = ValueState(ws_.s);
  step.f0 = ValueState(ws_.f);
  return step;
}

// Budgets per revolution (counted from the call's start, plus one) and a state that stays
// finite and inside 50 mm: past them the simulation has gone wrong, and stops with a message.
template <typename T, typename Sink>
bool EventLocatedIntegrator<T, Sink>::WithinBudgets(const StepAttempt<T>& step,
                                                    std::string* why) const {
  const double revs = (profile_.Theta(step.t0) - ws_.theta_start) / (2 * kPi) + 1.0;
  const long tried = ws_.stats.steps + ws_.stats.rejected;
  if (tried > opt_.max_steps_per_rev * revs) {
    *why = "step budget exceeded (" + std::to_string(tried) + " steps in " +
           std::to_string(revs) + " revolutions)";
    return false;
  }
  if (ws_.stats.events > opt_.max_events_per_rev * revs) {
    *why = "event budget exceeded (" + std::to_string(ws_.stats.events) + " events)";
    return false;
  }
  const State& s = step.s0;
  if (!(std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(s.vx) && std::isfinite(s.vy))) {
    *why = "non-finite state";
    return false;
  }
  if (s.x * s.x + s.y * s.y > 0.05 * 0.05) {
    *why = "diverged: |r| > 50 mm";
    return false;
  }
  return true;
}

// An event due right now: simultaneous with the one just handled, or an inconsistent start.
// *handled says whether one fired; false when too many fire without time advancing.
template <typename T, typename Sink>
bool EventLocatedIntegrator<T, Sink>::HandlePendingEvent(const StepAttempt<T>& step,
                                                         bool* handled) {
  const KinematicsT<double> kin = Kinematics(profile_, step.t0);
  for (EventKind kind : kAllEvents) {
    if (!EventActive(kind, value_, ws_.mode)) continue;
    const double h = EventFunction(kind, value_, ws_.mode, kin, step.s0);
    if (!(h > kOnSurface * EventScale(kind, value_, step.omega))) continue;
    SwitchMode(kind, step.t0);
    *handled = true;
    if (++ws_.zero_time_events > 1000) return false;
    UpdateRate();
    return true;
  }
  return true;
}

// Closed form where the mode is linear and the speed constant (the step ends on a knot), with
// derivatives (Jet) too as long as the flow's matrix carries none (linear_flow.h). The segment
// continues the last step's when that ended on this flow at the same speed (double only), and
// starts afresh at the current state otherwise.
template <typename T, typename Sink>
void EventLocatedIntegrator<T, Sink>::ChooseFlow(StepAttempt<T>* step) {
  const bool constant_speed = profile_.Acceleration(step->t0) == 0.0;
  if (!(opt_.closed_form && constant_speed && LinearFlow::MatrixIsConstant(model_, ws_.mode))) {
    ChooseSeries(step, constant_speed);
    return;
  }
  CachedFlow& cached = FlowOf(ws_.mode);
  if (!cached.ok) {
    ChooseSeries(step, constant_speed);
    return;
  }
  const bool new_speed = cached.omega != step->omega;  // a new forcing: no continuation
  if (new_speed) {
    cached.flow.SetSpeed(step->omega);
    cached.omega = step->omega;
  }
  step->flow = &cached.flow;
  step->continues = !new_speed && step->previous_flow == step->flow;
  if (step->continues) {
    step->flow->Continue(ws_.continued_tau);  // the state is its last At() exactly
  } else {
    step->flow->Start(step->s0, profile_.Theta(step->t0));
  }
}

// No closed form: outside the dead band at constant speed, the Taylor series from the current
// state (its order from the options), else Dormand-Prince.
template <typename T, typename Sink>
void EventLocatedIntegrator<T, Sink>::ChooseSeries(StepAttempt<T>* step, bool constant_speed) {
  if (!opt_.taylor || !constant_speed || !TaylorFlow<T>::Applies(value_, ws_.mode)) return;
  ws_.series.Expand(model_, ws_.mode, profile_.Theta(step->t0), step->omega, ws_.s,
                    taylor_order_);
  step->taylor = true;
}

template <typename T, typename Sink>
CachedFlow& EventLocatedIntegrator<T, Sink>::FlowOf(const Mode& mode) {
  for (CachedFlow& cached : ws_.flows) {
    if (SameMode(cached.mode, mode)) return cached;
  }
  ws_.flows.push_back({mode, false, 0.0, LinearFlow{}});
  CachedFlow& cached = ws_.flows.back();
  cached.ok = cached.flow.Build(value_, mode);
  cached.omega = -1;
  return cached;
}

// Step length: the controller's proposal (or the closed form's resolution), capped per
// revolution, ending on knots and t_end. False when no time is left to step (underflow).
template <typename T, typename Sink>
bool EventLocatedIntegrator<T, Sink>::ProposeStep(StepAttempt<T>* step) const {
  const double revs_max = step->flow ? std::max(opt_.max_step_revs, opt_.closed_form_step_revs)
                                     : opt_.max_step_revs;
  const double hmax = revs_max * 2 * kPi / step->omega;
  step->h_controller = ws_.h > 0 ? ws_.h : 0.05 * hmax;
  if (step->flow) {
    step->h = std::min({step->flow->max_step(), hmax, ws_.grazing_cap});
  } else if (step->taylor) {
    const double hmax_proven = std::max(opt_.max_step_revs, opt_.taylor_step_revs) * 2 * kPi /
                               step->omega;  // ProveEventFree() cuts to hmax if unproven
    step->h = std::min({ws_.series.StepFor(opt_.rtol, opt_.atol_position, opt_.atol_velocity),
                        hmax_proven, ws_.grazing_cap});
  } else {
    step->h = std::min(step->h_controller, hmax);
  }
  step->t_stop = t_end_;
  const auto& knots = profile_.knots();
  const auto knot =
      std::upper_bound(knots.begin(), knots.end(), step->t0 * (1 + 1e-15) + 1e-300);
  if (knot != knots.end()) step->t_stop = std::min(step->t_stop, *knot);
  if (ReachesStop(*step, step->h)) {
    step->h = step->t_stop - step->t0;
    step->lands = true;
  }
  return step->h > 0;
}

template <typename T, typename Sink>
bool EventLocatedIntegrator<T, Sink>::ReachesStop(const StepAttempt<T>& step, double tau) const {
  return step.t0 + tau >= step.t_stop - 1e-12 * std::max(1.0, std::abs(step.t_stop));
}

// Free of events for longer than a step, provably (LinearFlow::ProvenBelow): one step to where
// that ends, without the event tests. Only on the closed form, where every active event
// function is affine in the state, and not while a grazing rejection caps the step.
template <typename T, typename Sink>
void EventLocatedIntegrator<T, Sink>::ProveEventFree(StepAttempt<T>* step) {
  if (step->taylor) {
    step->proven = SeriesEventFree(*step);
    const double hmax = opt_.max_step_revs * 2 * kPi / step->omega;
    if (!step->proven && step->h > hmax) {
      // The same series, a shorter step: the event search's resolution.
      step->h = hmax;
      step->lands = ReachesStop(*step, hmax);
      if (step->lands) step->h = step->t_stop - step->t0;
      step->proven = SeriesEventFree(*step);
    }
    return;
  }
  const bool retry_is_futile = ws_.proof_ended_short;
  ws_.proof_ended_short = false;
  if (!step->flow || step->lands || ws_.grazing_cap != HUGE_VAL ||
      (retry_is_futile && step->continues)) {
    return;
  }
  const double safe = EventFreeSpan(*step);
  if (!(safe >= step->h)) return;
  step->proven = true;
  if (ReachesStop(*step, safe)) {
    step->h = step->t_stop - step->t0;
    step->lands = true;
  } else {
    step->h = safe;
    ws_.proof_ended_short = true;
  }
}

// Whether every active event function stays below its surface over the whole Taylor step, by
// the bounds of its series (the affine ones and the clearance); false if one has none.
template <typename T, typename Sink>
bool EventLocatedIntegrator<T, Sink>::SeriesEventFree(const StepAttempt<T>& step) const {
  for (EventKind kind : kAllEvents) {
    if (!EventActive(kind, value_, ws_.mode)) continue;
    const double margin = kOnSurface * EventScale(kind, value_, step.omega);
    double bound = 0;
    if (kind == EventKind::kDeadband) {
      bound = ws_.series.ClearanceUpperBound(value_.db, step.h);
    } else {
      Eigen::Vector4d a;
      double a0 = 0;
      if (!EventAffine(kind, value_, ws_.mode, step.omega, &a, &a0)) return false;
      bound = ws_.series.AffineUpperBound(a.data(), a0, step.h);
    }
    if (!(bound < -margin)) return false;
  }
  return true;
}

// How long every active event function provably stays below its surface (up to t_stop), in
// multiples of the step; 0 if one is not affine in the state. The affinity of all of them is
// checked first: inside the dead band the clearance's function is quadratic, and the contact's
// proof before it would walk chunk by chunk to the end of the hold for nothing (4 % of the
// 50 um dead-band sweep).
template <typename T, typename Sink>
double EventLocatedIntegrator<T, Sink>::EventFreeSpan(const StepAttempt<T>& step) const {
  Eigen::Vector4d a[kAllEvents.size()];
  double a0[kAllEvents.size()] = {};
  bool active[kAllEvents.size()] = {};
  for (size_t i = 0; i < kAllEvents.size(); ++i) {
    const EventKind kind = kAllEvents[i];
    active[i] = EventActive(kind, value_, ws_.mode);
    if (active[i] && !EventAffine(kind, value_, ws_.mode, step.omega, &a[i], &a0[i])) return 0;
  }
  double safe = step.t_stop - step.t0;
  for (size_t i = 0; i < kAllEvents.size(); ++i) {
    if (!active[i]) continue;
    const double margin = kOnSurface * EventScale(kAllEvents[i], value_, step.omega);
    safe = std::min(safe, step.flow->ProvenBelow(a[i], a0[i], margin, step.h, safe));
    if (safe < step.h) break;
  }
  return safe;
}

// The step itself: exact on the closed form (error 0), else Dormand-Prince 5(4) with its error
// estimate.
template <typename T, typename Sink>
void EventLocatedIntegrator<T, Sink>::TakeStep(StepAttempt<T>* step) {
  if (step->flow) {
    if constexpr (std::is_same_v<T, double>) {
      step->end.s1 = step->flow->AtWithRate(step->h, &step->end.f1);
    } else {
      step->end.s1 = ExactAt(*step, step->h);
      step->end.f1 =
          Derivative(model_, ws_.mode, Kinematics(profile_, T(step->t0 + step->h)), step->end.s1);
    }
    step->end.error = 0.0;
    step->end.rhs = 1;
  } else if (step->taylor) {
    // The rate at the end from the field itself (the next step's k1 and the samples' Hermite
    // data must be the field's, not the series' derivative).
    step->end.s1 = ws_.series.At(step->h);
    step->end.f1 = Derivative(model_, ws_.mode, Kinematics(profile_, step->t0 + step->h),
                              step->end.s1, ws_.series.angle());
    step->end.error = 0.0;
    step->end.rhs = 1;
  } else {
    step->end = DormandPrinceStep(model_, ws_.mode, profile_, ws_.t, ws_.s, ws_.f, step->h,
                                  opt_.rtol, opt_.atol_position, opt_.atol_velocity);
  }
  ws_.stats.rhs += step->end.rhs;
}

// The closed-form state tau after the step's start, in the model's scalar.
template <typename T, typename Sink>
StateT<T> EventLocatedIntegrator<T, Sink>::ExactAt(const StepAttempt<T>& step, double tau) const {
  if constexpr (std::is_same_v<T, double>) {
    return step.flow->At(tau);
  } else {
    return step.flow->AtT(model_, ws_.s, profile_.Theta(step.t0), tau);
  }
}

// A step whose local error is over the tolerance: the controller's shorter retry. False on
// underflow.
template <typename T, typename Sink>
bool EventLocatedIntegrator<T, Sink>::ShrinkAfterError(const StepAttempt<T>& step) {
  ++ws_.stats.rejected;
  const double error = step.end.error;
  const double fac = std::isfinite(error) ? std::max(0.2, 0.9 * std::pow(error, -0.2)) : 0.2;
  ws_.h = step.h * fac;
  return !(ws_.h < 1e-14 * std::max(1.0, step.t0));
}

// The earliest crossing of an active event function on the step, in double; none on a proven
// step.
template <typename T, typename Sink>
EventHit EventLocatedIntegrator<T, Sink>::LocateEvent(const StepAttempt<T>& step) {
  EventHit hit;
  if (step.proven) return hit;
  const State s1 = ValueState(step.end.s1), f1 = ValueState(step.end.f1);
  for (EventKind kind : kAllEvents) {
    if (!EventActive(kind, value_, ws_.mode)) continue;
    const EventBracket bracket = BracketEvent(kind, step, s1, f1, &hit.grazing);
    if (bracket.b < 0 || bracket.a >= hit.u) continue;
    const double u = RefineEvent(kind, step, bracket);
    if (u < hit.u) {
      hit.u = u;
      hit.kind = kind;
    }
  }
  return hit;
}

// Where on the step one event function crosses from h <= 0 to h > 0, from its values and rates
// at both ends (a cubic Hermite model of h) checked against the re-stepped state. Sets *grazing
// where it cannot tell: an approach that may just touch the surface.
template <typename T, typename Sink>
EventBracket EventLocatedIntegrator<T, Sink>::BracketEvent(EventKind kind,
                                                           const StepAttempt<T>& step,
                                                           const State& s1, const State& f1,
                                                           bool* grazing) {
  EventBracket br;
  const double tv = step.t0, h = step.h;
  br.h0 = EventFunction(kind, value_, ws_.mode, Kinematics(profile_, tv), step.s0);
  br.h1 = EventFunction(kind, value_, ws_.mode, Kinematics(profile_, tv + h), s1);
  // Just after an event the state lies on the surface up to rounding, of either sign; so does
  // the propagated state a tiny time later, and the closed form's rounding differs from the
  // projection's. A bracket [0, b] there finds a root in that rounding and the event chatters;
  // the direction test below decides instead.
  const bool on_surface = std::abs(br.h0) <= kOnSurface * EventScale(kind, value_, step.omega);
  if (br.h0 > 0 || on_surface) br.h0 = 0;
  const double d0 = EventRate(kind, value_, ws_.mode, profile_, tv, step.s0, step.f0) * h;
  const double d1 = EventRate(kind, value_, ws_.mode, profile_, tv + h, s1, f1) * h;
  double um = 0, vm = 0;  // the cubic model's extremum: where, and its value
  if (br.h1 > 0) {
    if (br.h0 < 0 || d0 > 0) {  // d0 > 0: leaves the surface on the wrong side at once
      br.a = 0;
      br.b = 1;
      return br;
    }
    // Moves into the mode's side: bracket from a time where h is verifiably negative, the
    // cubic model's minimum or, failing that, halvings toward the start (h ~ d0 u).
    if (CubicExtremum(br.h0, d0, br.h1, d1, false, &um, &vm) &&
        EventAlongStep(kind, step, um) <= 0) {
      br.a = um;
    }
    for (int k = 0; k < 8 && br.a < 0 && d0 < 0; ++k) {
      um = std::ldexp(0.5, -2 * k);
      if (EventAlongStep(kind, step, um) < 0) br.a = um;
    }
    if (br.a >= 0) {
      br.b = 1;
    } else {
      *grazing = true;  // cannot tell; retry with a shorter step
    }
  } else if (d0 > 0 && d1 < 0) {
    if (CubicExtremum(br.h0, d0, br.h1, d1, true, &um, &vm) &&
        vm > -0.25 * std::max(std::abs(br.h0), std::abs(br.h1)) &&
        EventAlongStep(kind, step, um) > 0) {
      br.a = 0;  // two crossings inside the step: take the first
      br.b = um;
    }
  }
  return br;
}

// Illinois regula falsi on the true (re-stepped) event function. On the closed form the rate
// is exact too: Newton steps inside the bracket, done once a step is below tolerance (3-4
// evaluations where regula falsi takes 10-15). Returns the crossing's step fraction.
template <typename T, typename Sink>
double EventLocatedIntegrator<T, Sink>::RefineEvent(EventKind kind, const StepAttempt<T>& step,
                                                    const EventBracket& bracket) {
  const double h = step.h;
  double a = bracket.a, b = bracket.b;
  double fa = a == 0 ? bracket.h0 : EventAlongStep(kind, step, a);
  double fb = b == 1 ? bracket.h1 : EventAlongStep(kind, step, b);
  int side = 0;
  const double tol = 4e-16 * std::max(1.0, step.t0);
  double u_newton = -1;
  for (int it = 0; it < 100 && (b - a) * h > tol; ++it) {
    double u = (fb - fa) != 0 ? b - fb * (b - a) / (fb - fa) : 0.5 * (a + b);
    if (u_newton > a && u_newton < b) u = u_newton;
    if (!(u > a && u < b)) u = 0.5 * (a + b);
    double rate = 0;
    const double fu = step.flow ? EventOnFlow(kind, step, u, &rate) : EventAlongStep(kind, step, u);
    if (fu > 0) {
      b = u;
      fb = fu;
      if (side == 1) fa *= 0.5;
      side = 1;
    } else {
      a = u;
      fa = fu;
      if (side == -1) fb *= 0.5;
      side = -1;
    }
    if (step.flow && rate != 0 && std::isfinite(rate)) {
      const double newton = -fu / (rate * h);
      if (std::abs(newton) * h <= tol) {
        b = std::clamp(u + newton, a, b);  // the root to rounding; the event-time correction
        break;                             // in ReachEvent absorbs what is left of h there
      }
      u_newton = u + newton;
    }
  }
  return b;
}

// The event function u h into the step, by the closed form or a Dormand-Prince step from the
// start (its evaluations counted).
template <typename T, typename Sink>
double EventLocatedIntegrator<T, Sink>::EventAlongStep(EventKind kind, const StepAttempt<T>& step,
                                                       double u) {
  const double tu = step.t0 + u * step.h;
  if (step.flow) {
    return EventFunction(kind, value_, ws_.mode, Kinematics(profile_, tu),
                         step.flow->At(u * step.h));
  }
  if (step.taylor) {
    return EventFunction(kind, value_, ws_.mode, Kinematics(profile_, tu),
                         ws_.series.ValueAt(u * step.h));
  }
  StepResult<double> q = DormandPrinceStep(value_, ws_.mode, profile_, step.t0, step.s0, step.f0,
                                           u * step.h, opt_.rtol, opt_.atol_position,
                                           opt_.atol_velocity);
  ws_.stats.rhs += q.rhs;
  return EventFunction(kind, value_, ws_.mode, Kinematics(profile_, tu), q.s1);
}

// The event function and its exact rate on the closed form (no stepping).
template <typename T, typename Sink>
double EventLocatedIntegrator<T, Sink>::EventOnFlow(EventKind kind, const StepAttempt<T>& step,
                                                    double u, double* rate) const {
  const KinematicsT<double> kin = Kinematics(profile_, step.t0 + u * step.h);
  const State z = step.flow->At(u * step.h);
  const bool needs_f = kind == EventKind::kSlip || kind == EventKind::kSeparate;
  *rate = EventRateAnalytic(kind, value_, ws_.mode, kin, z,
                            needs_f ? Derivative(value_, ws_.mode, kin, z) : z);
  return EventFunction(kind, value_, ws_.mode, kin, z);
}

// A grazing approach the bracketing could not decide: retry a quarter as long. False when the
// step gets too short.
template <typename T, typename Sink>
bool EventLocatedIntegrator<T, Sink>::ShrinkForGrazing(const StepAttempt<T>& step) {
  ws_.h = step.h * 0.25;
  if (step.flow || step.taylor) ws_.grazing_cap = ws_.h;  // their step is not the controller's
  ++ws_.stats.rejected;
  return !(ws_.h < 1e-13 * std::max(1.0, step.t0));
}

// Steps to the located event, switches the mode there (HandleEvent: Eq. (3)'s contact, the
// dead band, friction reversal, Eq. (4)'s impact) and goes on from the event's time value.
template <typename T, typename Sink>
void EventLocatedIntegrator<T, Sink>::StepToEvent(const StepAttempt<T>& step, const EventHit& hit) {
  T te;
  StateT<T> se;
  ReachEvent(step, hit, &te, &se);
  const StateT<T> fe = Derivative(model_, ws_.mode, Kinematics(profile_, te), se);
  ++ws_.stats.rhs;
  const double tev = ValueOf(te);
  if (samples_) {
    // Interpolate toward the pre-event state at the fixed time value(t_e) (weights are plain).
    const T lag = te - T(tev);
    const StateT<T> sf{se.x - fe.x * lag, se.y - fe.y * lag, se.vx - fe.vx * lag,
                       se.vy - fe.vy * lag};
    const TaylorFlow<T>* series = step.taylor ? &ws_.series : nullptr;
    if (ws_.next_sample != sample_times_.end() && *ws_.next_sample <= tev) {
      EmitSamples(tev, ws_.t, ws_.s, ws_.f, T(tev), sf, fe, step.flow, series);
    }
    samples_->Span(tev - step.t0, step.omega, ws_.s, ws_.f, sf, fe, step.flow, series);
  }
  ws_.t = te;
  ws_.s = se;
  SwitchMode(hit.kind, tev);
  ++ws_.stats.steps;
  if (step.flow) ++ws_.stats.closed_form_steps;
  if (step.taylor) ++ws_.stats.taylor_steps;
  UpdateRate();
  // Back to a time without derivatives: the state at the fixed time value(t_e) is
  // s+ - f+ (t_e - value(t_e)), which completes the saltation term -f+ dt_e/dp.
  const T shift = te - T(tev);
  const StateT<T>& s = ws_.s;
  const StateT<T>& f = ws_.f;
  ws_.s = {s.x - f.x * shift, s.y - f.y * shift, s.vx - f.vx * shift, s.vy - f.vy * shift};
  ws_.t = T(tev);
  if constexpr (!std::is_arithmetic_v<T>) UpdateRate();  // k1 of the next step, shifted
  ws_.zero_time_events = hit.u * step.h > 0 ? 0 : ws_.zero_time_events + 1;
  ws_.grazing_cap = HUGE_VAL;
  if (!step.taylor) ws_.h = step.h;
}

// Steps to the event, then corrects the event time by the implicit function theorem so that
// derivatives carry d(t_e)/d(parameters): dt = -g(t*, s*) / g'(t*), s_e = s* + f* dt.
template <typename T, typename Sink>
void EventLocatedIntegrator<T, Sink>::ReachEvent(const StepAttempt<T>& step, const EventHit& hit,
                                                 T* te, StateT<T>* se) {
  const double hu = hit.u * step.h;
  StepResult<T> q;
  if (step.flow) {
    q.s1 = ExactAt(step, hu);
    q.f1 = Derivative(model_, ws_.mode, Kinematics(profile_, T(step.t0 + hu)), q.s1);
    q.rhs = 1;
  } else if (step.taylor) {
    q.s1 = ws_.series.At(hu);
    q.f1 = Derivative(model_, ws_.mode, Kinematics(profile_, step.t0 + hu), q.s1);
    q.rhs = 1;
  } else {
    q = DormandPrinceStep(model_, ws_.mode, profile_, ws_.t, ws_.s, ws_.f, hu, opt_.rtol,
                          opt_.atol_position, opt_.atol_velocity);
  }
  ws_.stats.rhs += q.rhs;
  const T tq = ws_.t + hu;
  const T g = EventFunction(hit.kind, model_, ws_.mode, Kinematics(profile_, tq), q.s1);
  const double rate = EventRate(hit.kind, value_, ws_.mode, profile_, ValueOf(tq),
                                ValueState(q.s1), ValueState(q.f1));
  *te = tq;
  *se = q.s1;
  if (rate != 0 && std::isfinite(rate)) {
    const T dt = -g / rate;
    *te = tq + dt;
    *se = {q.s1.x + q.f1.x * dt, q.s1.y + q.f1.y * dt, q.s1.vx + q.f1.vx * dt,
           q.s1.vy + q.f1.vy * dt};
  }
}

// The whole step: its samples, its end as the new state, and the next step's proposal (the
// controller's, or kept across a closed-form step).
template <typename T, typename Sink>
void EventLocatedIntegrator<T, Sink>::AcceptStep(const StepAttempt<T>& step) {
  T t1 = ws_.t + step.h;
  if (step.lands) SetValue(&t1, step.t_stop);  // land exactly on the knot or the end
  const double t1v = ValueOf(t1);
  if (samples_) {
    const TaylorFlow<T>* series = step.taylor ? &ws_.series : nullptr;
    EmitSamples(t1v, ws_.t, ws_.s, ws_.f, t1, step.end.s1, step.end.f1, step.flow, series);
    samples_->Span(step.h, step.omega, ws_.s, ws_.f, step.end.s1, step.end.f1, step.flow,
                   series);
  }
  ws_.t = t1;
  ws_.s = step.end.s1;
  ws_.f = step.end.f1;
  ++ws_.stats.steps;
  ws_.zero_time_events = 0;
  ws_.grazing_cap = HUGE_VAL;
  if (step.flow) {
    ++ws_.stats.closed_form_steps;
    if (std::is_same_v<T, double> && !step.lands) {
      // The next step starts where this one's closed form ended (h after its start; t1 is
      // t + h rounded, a difference of an ulp of t).
      ws_.continued = step.flow;
      ws_.continued_tau = step.h;
    }
    ws_.h = step.h_controller;
  } else if (step.taylor) {
    ++ws_.stats.taylor_steps;
    ws_.h = step.h_controller;  // the series chooses its own steps: keep Dormand-Prince's
  } else {
    ws_.h = step.h *
            std::min(5.0, std::max(0.2, 0.9 * std::pow(std::max(step.end.error, 1e-10), -0.2)));
  }
}

// HandleEvent at the current time (the state onto the new mode's side, impacts counted), logged.
template <typename T, typename Sink>
void EventLocatedIntegrator<T, Sink>::SwitchMode(EventKind kind, double t_log) {
  HandleEvent(kind, model_, Kinematics(profile_, ws_.t), &ws_.s, &ws_.mode, &ws_.stats.impacts);
  ++ws_.stats.events;
  if (opt_.record_events) ws_.stats.log.push_back({t_log, static_cast<int>(kind), ws_.mode});
}

// The rate at the current state in the current mode, Eq. (1)-(2).
template <typename T, typename Sink>
void EventLocatedIntegrator<T, Sink>::UpdateRate() {
  ws_.f = Derivative(model_, ws_.mode, Kinematics(profile_, ws_.t), ws_.s);
  ++ws_.stats.rhs;
}

// The samples up to t_lim of the step from (ta, sa, fa) to (tb, sb, fb): from the closed form
// or the Taylor series where the step has one, else by quintic Hermite interpolation.
template <typename T, typename Sink>
void EventLocatedIntegrator<T, Sink>::EmitSamples(double t_lim, const T& ta, const StateT<T>& sa,
                                                  const StateT<T>& fa, const T& tb,
                                                  const StateT<T>& sb, const StateT<T>& fb,
                                                  const LinearFlow* exact,
                                                  const TaylorFlow<T>* series) {
  auto& it = ws_.next_sample;
  auto last = it;
  while (last != sample_times_.end() && *last <= t_lim) ++last;
  if (last == it) return;
  if (series) {
    if constexpr (Sink::kPositionsOnly && std::is_same_v<T, double>) {
      // In batches, so that the series evaluates several samples at once (PositionsAt).
      constexpr int kBatch = 16;
      double tau[kBatch], x[kBatch], y[kBatch];
      while (it != last) {
        const int n = static_cast<int>(std::min<std::ptrdiff_t>(kBatch, last - it));
        for (int i = 0; i < n; ++i) tau[i] = it[i] - ValueOf(ta);
        series->PositionsAt(tau, n, x, y);
        for (int i = 0; i < n; ++i) samples_->Put(it[i], x[i], y[i], x[i], y[i]);
        it += n;
      }
      return;
    }
    for (; it != last; ++it) {
      if constexpr (Sink::kPositionsOnly) {
        T x, y;
        series->PositionAt(*it - ValueOf(ta), &x, &y);
        samples_->Put(*it, x, y, x, y);
      } else {
        const StateT<T> z = series->At(*it - ValueOf(ta));
        samples_->Put(*it, z.x, z.y, z.vx, z.vy);
      }
    }
    return;
  }
  if (exact) {
    if constexpr (std::is_same_v<T, double>) {
      samples_->PutExact(*exact, &*it, static_cast<int>(last - it), ta);
    } else {
      for (; it != last; ++it) {
        const double ts = *it;
        const StateT<T> z = exact->AtT(model_, sa, profile_.Theta(ValueOf(ta)), ts - ValueOf(ta));
        samples_->Put(ts, z.x, z.y, z.vx, z.vy);
      }
    }
    it = last;
    return;
  }
  // Step times carry no derivatives (they are reset to plain values after each event), so the
  // interpolation weights are plain numbers.
  const double hspan = ValueOf(tb) - ValueOf(ta);
  for (; it != last; ++it) {
    const double ts = *it;
    const double u = hspan > 0 ? (ts - ValueOf(ta)) / hspan : 0.0;
    T x, vx, y, vy;
    QuinticHermite(sa.x, sa.vx, fa.vx, sb.x, sb.vx, fb.vx, hspan, u, &x, &vx);
    QuinticHermite(sa.y, sa.vy, fa.vy, sb.y, sb.vy, fb.vy, hspan, u, &y, &vy);
    samples_->Put(ts, x, y, vx, vy);
  }
}

template <typename T, typename Sink>
SimulationStatus EventLocatedIntegrator<T, Sink>::Finish(PhaseT<T>* phase) {
  phase->t = ws_.t;
  phase->s = ws_.s;
  phase->mode = ws_.mode;
  phase->h = ws_.h;
  if (stats_out_) AddStats(ws_.stats, stats_out_);
  return SimulationStatus{};
}

template <typename T, typename Sink>
SimulationStatus EventLocatedIntegrator<T, Sink>::Fail(const std::string& why, double t) {
  if (stats_out_) AddStats(ws_.stats, stats_out_);
  return SimulationStatus{false, FailureMessage(value_, profile_, t, why)};
}

// Advance() with the samples going to a sink (SampleList, PositionList; none if null).
template <typename T, typename Sink>
SimulationStatus AdvanceTo(const ModelT<T>& model, const SpeedProfile& profile,
                           const IntegratorOptions& opt, PhaseT<T>* phase, double t_end,
                           const std::vector<double>& sample_times, Sink* samples,
                           SimulationStats* stats_out) {
  return EventLocatedIntegrator<T, Sink>(model, profile, opt, t_end, sample_times, samples,
                                         stats_out)
      .Run(phase);
}

}  // namespace detail
}  // namespace rubid
