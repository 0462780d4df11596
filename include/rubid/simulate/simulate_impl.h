// The event-located integrator behind Advance(). Included by simulate.cpp (double) and by any
// translation unit that needs another scalar (ceres::Jet) — see simulate.h.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "rubid/model/scalar.h"
#include "rubid/simulate/dopri5.h"
#include "rubid/simulate/events.h"
#include "rubid/simulate/linear_flow.h"
#include "rubid/simulate/simulate.h"
#include "rubid/util/units.h"

namespace rubid {
namespace detail {

// Time derivative of an event function along the flow, by a central difference in time (only
// its value is needed: it scales the implicit-function correction of the event time).
inline double EventRate(EventKind kind, const Model& p, const Mode& mode,
                        const SpeedProfile& profile, double t, const State& s, const State& f) {
  const double exact = EventRateAnalytic(kind, p, mode, Kinematics(profile, t), s, f);
  if (!std::isnan(exact)) return exact;
  const double eps = 1e-6 * 2.0 * kPi / std::max(1.0, profile.Omega(t));
  auto h = [&](double dt) {
    return EventFunction(kind, p, mode, Kinematics(profile, t + dt), Axpy(s, dt, f));
  };
  return (h(eps) - h(-eps)) / (2.0 * eps);
}

// Typical size of an event function, to tell "on the surface" (|h| below kOnSurface times it:
// the rounding left by HandleEvent's projection) from a state clearly on one side.
inline double EventScale(EventKind kind, const Model& p, double omega) {
  switch (kind) {
    case EventKind::kContact: return p.d;
    case EventKind::kDeadband: return p.db * p.db;
    case EventKind::kSlip: return omega * p.Rs;
    case EventKind::kRelease: return p.k * p.d + p.m * p.e * omega * omega + std::abs(p.W);
    case EventKind::kSeparate:  // Hunt-Crossley: a factor; Kelvin-Voigt: a force
      return p.law == ContactLaw::kKelvinVoigt ? p.Kc * p.d + p.Cc * omega * p.d : 1.0;
  }
  return 1.0;
}
constexpr double kOnSurface = 1e-9;

// Cubic Hermite model of h on [0, 1]: extremum of a0 + a1 u + a2 u^2 + a3 u^3 inside (0, 1).
inline bool CubicExtremum(double h0, double d0, double h1, double d1, bool want_max, double* u,
                          double* value) {
  const double a1 = d0, a2 = -3 * h0 - 2 * d0 + 3 * h1 - d1, a3 = 2 * h0 + d0 - 2 * h1 + d1;
  double roots[2];
  int n = 0;
  if (std::abs(a3) < 1e-14 * (std::abs(a1) + std::abs(a2))) {
    if (a2 != 0) roots[n++] = -a1 / (2 * a2);
  } else {
    const double disc = a2 * a2 - 3 * a1 * a3;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      roots[n++] = (-a2 + sq) / (3 * a3);
      roots[n++] = (-a2 - sq) / (3 * a3);
    }
  }
  bool found = false;
  for (int i = 0; i < n; ++i) {
    const double r = roots[i];
    if (!(r > 0 && r < 1)) continue;
    const double v = h0 + r * (a1 + r * (a2 + r * a3));
    const double curv = 2 * a2 + 6 * a3 * r;
    if (want_max ? curv > 0 : curv < 0) continue;
    if (!found || (want_max ? v > *value : v < *value)) {
      *u = r;
      *value = v;
      found = true;
    }
  }
  return found;
}

// Where AdvanceTo() puts its samples. Advance(): SampleT records, with the shaft angle.
template <typename T>
struct SampleList {
  std::vector<SampleT<T>>* out;
  const SpeedProfile* profile;
  void Put(double t, const T& x, const T& y, const T& vx, const T& vy) {
    out->push_back({t, T(profile->Theta(t)), x, y, vx, vy});
  }
  // The closed form's samples at t[0..n) of a segment that started at t0 (double only).
  void PutExact(const LinearFlow& flow, const double* t, int n, double t0) {
    flow.SampleRun<4>(t, n, t0, [&](int j, const double* z) {
      out->push_back({t[j], profile->Theta(t[j]), z[0], z[1], z[2], z[3]});
    });
  }
};
// SampleRevolutions(): the positions only, straight into a record's x and y, sized beforehand
// (building SampleT records and copying them out was a fifth of a 10-rpm sweep's instructions,
// callgrind). n counts the samples put, also any past the capacity (then not stored).
template <typename T>
struct PositionList {
  T* x;
  T* y;
  std::size_t capacity;
  std::size_t n = 0;
  void Put(double, const T& xs, const T& ys, const T&, const T&) {
    if (n < capacity) {
      x[n] = xs;
      y[n] = ys;
    }
    ++n;
  }
  void PutExact(const LinearFlow& flow, const double* t, int count, double t0) {
    if (n + count <= capacity) {
      T* xo = x + n;
      T* yo = y + n;
      flow.SampleRun<2>(t, count, t0, [&](int j, const double* z) {
        xo[j] = z[0];
        yo[j] = z[1];
      });
    }
    n += count;
  }
};

}  // namespace detail

template <typename T>
Mode ConsistentMode(const ModelT<T>& model, const SpeedProfile& profile, double t,
                    const StateT<T>& s) {
  Mode mode;
  const double y = ValueOf(s.y), d = ValueOf(model.d);
  mode.contact = model.law != ContactLaw::kRebound && y > d;
  mode.outside_deadband =
      !(ValueOf(model.db) > 0) ||
      std::hypot(ValueOf(s.x), ValueOf(s.y)) > ValueOf(model.db);
  mode.slip_sign = ValueOf(s.vx) - profile.Omega(t) * ValueOf(model.Rs) > 0 ? 1 : -1;
  return mode;
}

namespace detail {

// Advance() with the samples going to a sink (SampleList, PositionList; none if null).
template <typename T, typename Sink>
SimulationStatus AdvanceTo(const ModelT<T>& model, const SpeedProfile& profile,
                           const IntegratorOptions& opt, PhaseT<T>* phase, double t_end,
                           const std::vector<double>& sample_times, Sink* samples,
                           SimulationStats* stats_out) {
  const Model pv = CastModel<double>(model, [](const T& v) { return ValueOf(v); });
  SimulationStatus status;
  SimulationStats stats;
  auto merge = [&]() {
    if (!stats_out) return;
    stats_out->steps += stats.steps;
    stats_out->rejected += stats.rejected;
    stats_out->rhs += stats.rhs;
    stats_out->events += stats.events;
    stats_out->impacts += stats.impacts;
    stats_out->closed_form_steps += stats.closed_form_steps;
    stats_out->log.insert(stats_out->log.end(), stats.log.begin(), stats.log.end());
  };
  auto fail = [&](const std::string& why, double t) {
    std::ostringstream os;
    os.precision(6);
    os << "simulation failed at t = " << t << " s, " << profile.Omega(t) * 60 / (2 * kPi)
       << " rpm (law " << LawName(pv.law);
    Model named = pv;  // every parameter that acts in this law, with its unit
    for (const std::string& name : ParameterNames()) {
      if (!LawHasParameter(pv.law, name)) continue;
      const std::string_view unit = ParameterUnit(name);
      os << ", " << name << " = " << *FindParameter(named, name)
         << (unit == "-" ? "" : " ") << (unit == "-" ? std::string_view() : unit);
    }
    os << "): " << why;
    status.ok = false;
    status.message = os.str();
    merge();
    return status;
  };
  std::string why;
  if (!pv.IsValid(&why)) return fail(why, ValueOf(phase->t));
  if (!opt.IsValid(&why)) return fail(why, ValueOf(phase->t));

  T t = phase->t;
  StateT<T> s = phase->s;
  Mode mode = phase->mode;
  const double t_start = ValueOf(t);
  const double theta_start = profile.Theta(t_start);
  // Samples from t_start on, with a rounding allowance (a sample requested exactly at the start).
  auto sample_it = std::lower_bound(sample_times.begin(), sample_times.end(),
                                    t_start - 1e-13 * std::max(1.0, std::abs(t_start)));
  const auto& knots = profile.knots();
  auto value_state = [](const StateT<T>& a) {
    return State{ValueOf(a.x), ValueOf(a.y), ValueOf(a.vx), ValueOf(a.vy)};
  };
  // The samples up to t_lim of the step from (ta, sa, fa) to (tb, sb, fb).
  auto emit_until = [&](double t_lim, const T& ta, const StateT<T>& sa, const StateT<T>& fa,
                        const T& tb, const StateT<T>& sb, const StateT<T>& fb,
                        const LinearFlow* exact) {
    auto last = sample_it;
    while (last != sample_times.end() && *last <= t_lim) ++last;
    if (last == sample_it) return;
    if (exact) {  // the closed form is exact between the step's ends
      if constexpr (std::is_same_v<T, double>) {
        samples->PutExact(*exact, &*sample_it, static_cast<int>(last - sample_it), ta);
      } else {
        for (; sample_it != last; ++sample_it) {
          const double ts = *sample_it;
          const StateT<T> z = exact->AtT(model, sa, profile.Theta(ValueOf(ta)), ts - ValueOf(ta));
          samples->Put(ts, z.x, z.y, z.vx, z.vy);
        }
      }
      sample_it = last;
      return;
    }
    // Step times carry no derivatives (they are reset to plain values after each event), so the
    // interpolation weights are plain numbers.
    const double hspan = ValueOf(tb) - ValueOf(ta);
    for (; sample_it != last; ++sample_it) {
      const double ts = *sample_it;
      const double u = hspan > 0 ? (ts - ValueOf(ta)) / hspan : 0.0;
      T x, vx, y, vy;
      QuinticHermite(sa.x, sa.vx, fa.vx, sb.x, sb.vx, fb.vx, hspan, u, &x, &vx);
      QuinticHermite(sa.y, sa.vy, fa.vy, sb.y, sb.vy, fb.vy, hspan, u, &y, &vy);
      samples->Put(ts, x, y, vx, vy);
    }
  };

  StateT<T> f = Derivative(model, mode, Kinematics(profile, t), s);
  ++stats.rhs;
  double h = phase->h;
  double cf_cap = HUGE_VAL;  // closed-form step cap after a grazing rejection
  // A proof (ProvenBelow) that ended short: its next chunk failed. The step that continues from
  // there starts on that chunk, so asking again would fail again (a third of the calls).
  bool proof_ended_short = false;
  long zero_time_events = 0;
  // Closed-form flows, one per mode seen (the mode fixes A; the speed only the forcing).
  struct CachedFlow {
    Mode mode;
    bool ok;
    double omega;
    LinearFlow flow;
  };
  std::vector<CachedFlow> flows;
  flows.reserve(8);
  // The flow whose last accepted step (of length continued_tau) ended at the current state.
  LinearFlow* continued = nullptr;
  double continued_tau = 0;
  auto same_mode = [](const Mode& a, const Mode& b) {
    return a.contact == b.contact && a.separated == b.separated && a.stuck == b.stuck &&
           a.outside_deadband == b.outside_deadband && a.slip_sign == b.slip_sign;
  };

  while (ValueOf(t) < t_end) {
    LinearFlow* const cont = continued;  // valid for this iteration only
    bool cont_ok = cont != nullptr;
    continued = nullptr;
    const double tv = ValueOf(t);
    const double omega = profile.Omega(tv);
    const double revs = (profile.Theta(tv) - theta_start) / (2 * kPi) + 1.0;
    if (stats.steps + stats.rejected > opt.max_steps_per_rev * revs) {
      return fail("step budget exceeded (" + std::to_string(stats.steps + stats.rejected) +
                  " steps in " + std::to_string(revs) + " revolutions)", tv);
    }
    if (stats.events > opt.max_events_per_rev * revs) {
      return fail("event budget exceeded (" + std::to_string(stats.events) + " events)", tv);
    }
    const State sv = value_state(s);
    if (!(std::isfinite(sv.x) && std::isfinite(sv.y) && std::isfinite(sv.vx) &&
          std::isfinite(sv.vy))) {
      return fail("non-finite state", tv);
    }
    if (sv.x * sv.x + sv.y * sv.y > 0.05 * 0.05) return fail("diverged: |r| > 50 mm", tv);

    // An event due right now (simultaneous with the one just handled, or an inconsistent start).
    {
      const KinematicsT<double> kin = Kinematics(profile, tv);
      bool fired = false;
      for (EventKind kind : kAllEvents) {
        if (!EventActive(kind, pv, mode)) continue;
        const double hv = EventFunction(kind, pv, mode, kin, sv);
        if (hv > detail::kOnSurface * detail::EventScale(kind, pv, omega)) {
          HandleEvent(kind, model, Kinematics(profile, t), &s, &mode, &stats.impacts);
          ++stats.events;
          if (opt.record_events) stats.log.push_back({tv, static_cast<int>(kind), mode});
          fired = true;
          break;
        }
      }
      if (fired) {
        if (++zero_time_events > 1000) return fail("events repeat without time advancing", tv);
        f = Derivative(model, mode, Kinematics(profile, t), s);
        ++stats.rhs;
        continue;
      }
    }

    // Closed form where the mode is linear and the speed constant (the step ends on a knot).
    // With derivatives (Jet) too, as long as the flow's matrix carries none (linear_flow.h).
    LinearFlow* flow = nullptr;
    {
      if (opt.closed_form && profile.Acceleration(tv) == 0.0 &&
          LinearFlow::MatrixIsConstant(model, mode)) {
        CachedFlow* c = nullptr;
        for (auto& cf : flows) {
          if (same_mode(cf.mode, mode)) c = &cf;
        }
        if (!c) {
          flows.push_back({mode, false, 0.0, LinearFlow{}});
          c = &flows.back();
          c->ok = c->flow.Build(pv, mode);
          c->omega = -1;
        }
        if (c->ok) {
          if (c->omega != omega) {
            if (cont == &c->flow) cont_ok = false;  // a new forcing: start afresh
            c->flow.SetSpeed(omega);
            c->omega = omega;
          }
          flow = &c->flow;
        }
      }
    }
    // Step length: the controller's proposal (or the closed form's resolution), capped per
    // revolution, ending on knots and t_end.
    const double hmax = (flow ? std::max(opt.max_step_revs, opt.closed_form_step_revs)
                              : opt.max_step_revs) * 2 * kPi / omega;
    if (!(h > 0)) h = 0.05 * hmax;
    const double h_ctrl = h;  // the controller's proposal survives closed-form steps
    h = flow ? std::min({flow->max_step(), hmax, cf_cap}) : std::min(h, hmax);
    double t_stop = t_end;
    const auto knot = std::upper_bound(knots.begin(), knots.end(), tv * (1 + 1e-15) + 1e-300);
    if (knot != knots.end()) t_stop = std::min(t_stop, *knot);
    bool lands = false;
    if (tv + h >= t_stop - 1e-12 * std::max(1.0, std::abs(t_stop))) {
      h = t_stop - tv;
      lands = true;
    }
    if (!(h > 0)) return fail("step size underflow", tv);

    // The closed-form state tau after the step's start (double path only).
    auto exact_at = [&](double tau) {
      if constexpr (std::is_same_v<T, double>) {
        return flow->At(tau);
      } else {
        return flow->AtT(model, s, profile.Theta(tv), tau);
      }
    };
    StepResult<T> r;
    // Free of events for longer than a step, provably (LinearFlow::ProvenBelow): one step to
    // where that ends, without the event tests. Only where every active event function is
    // affine in the state, and not while a grazing rejection caps the step.
    bool proven = false;
    const bool retry_is_futile = proof_ended_short;
    proof_ended_short = false;
    if (flow) {
      const bool continues = cont_ok && flow == cont;
      if (continues) {
        flow->Continue(continued_tau);  // s is its last At() exactly (double only)
      } else {
        flow->Start(sv, profile.Theta(tv));
      }
      if (!lands && cf_cap == HUGE_VAL && !(retry_is_futile && continues)) {
        double safe = t_stop - tv;
        for (EventKind kind : kAllEvents) {
          if (!EventActive(kind, pv, mode)) continue;
          Eigen::Vector4d a;
          double a0 = 0;
          if (!EventAffine(kind, pv, mode, omega, &a, &a0)) {
            safe = 0;
            break;
          }
          const double margin = detail::kOnSurface * detail::EventScale(kind, pv, omega);
          safe = std::min(safe, flow->ProvenBelow(a, a0, margin, h, safe));
          if (safe < h) break;
        }
        if (safe >= h) {
          proven = true;
          if (tv + safe >= t_stop - 1e-12 * std::max(1.0, std::abs(t_stop))) {
            h = t_stop - tv;
            lands = true;
          } else {
            h = safe;
            proof_ended_short = true;
          }
        }
      }
    }
    if (flow) {
      if constexpr (std::is_same_v<T, double>) {
        r.s1 = flow->AtWithRate(h, &r.f1);
      } else {
        r.s1 = exact_at(h);
        r.f1 = Derivative(model, mode, Kinematics(profile, T(tv + h)), r.s1);
      }
      r.error = 0.0;
      r.rhs = 1;
    } else {
      r = DormandPrinceStep(model, mode, profile, t, s, f, h, opt.rtol, opt.atol_position,
                            opt.atol_velocity);
    }
    stats.rhs += r.rhs;
    if (!(r.error <= 1.0)) {
      ++stats.rejected;
      const double fac = std::isfinite(r.error) ? std::max(0.2, 0.9 * std::pow(r.error, -0.2)) : 0.2;
      h *= fac;
      if (h < 1e-14 * std::max(1.0, tv)) return fail("step size underflow", tv);
      continue;
    }

    // Event detection on the accepted step, in double.
    const State s1v = value_state(r.s1);
    const State f0v = value_state(f), f1v = value_state(r.f1);
    double best_u = 2.0;
    EventKind best_kind = EventKind::kContact;
    bool reject_for_event = false;
    auto substep_h = [&](EventKind kind, double u) {
      const Model& p = pv;
      const double tu = tv + u * h;
      if (flow) return EventFunction(kind, p, mode, Kinematics(profile, tu), flow->At(u * h));
      StepResult<double> q = DormandPrinceStep(p, mode, profile, tv, sv, f0v, u * h, opt.rtol,
                                               opt.atol_position, opt.atol_velocity);
      stats.rhs += q.rhs;
      return EventFunction(kind, p, mode, Kinematics(profile, tu), q.s1);
    };
    // The event function and its exact rate on the closed form (value and rate, no stepping).
    auto exact_h = [&](EventKind kind, double u, double* rate) {
      const KinematicsT<double> kin = Kinematics(profile, tv + u * h);
      const State z = flow->At(u * h);
      const bool needs_f = kind == EventKind::kSlip || kind == EventKind::kSeparate;
      *rate = EventRateAnalytic(kind, pv, mode, kin, z, needs_f ? Derivative(pv, mode, kin, z) : z);
      return EventFunction(kind, pv, mode, kin, z);
    };
    for (EventKind kind : kAllEvents) {
      if (proven || !EventActive(kind, pv, mode)) continue;
      double h0 = EventFunction(kind, pv, mode, Kinematics(profile, tv), sv);
      const double h1 = EventFunction(kind, pv, mode, Kinematics(profile, tv + h), s1v);
      // Just after an event the state lies on the surface up to rounding, of either sign; so
      // does the propagated state a tiny time later, and the closed form's rounding differs
      // from the projection's. A bracket [0, b] there finds a root in that rounding and the
      // event chatters (issue 7); the direction test below decides instead.
      const bool on_surface =
          std::abs(h0) <= detail::kOnSurface * detail::EventScale(kind, pv, omega);
      if (h0 > 0 || on_surface) h0 = 0;
      const double d0 = detail::EventRate(kind, pv, mode, profile, tv, sv, f0v) * h;
      const double d1 = detail::EventRate(kind, pv, mode, profile, tv + h, s1v, f1v) * h;
      double a = -1, b = -1;  // bracket in step fractions, h(a) <= 0 < h(b)
      if (h1 > 0) {
        if (h0 < 0) {
          a = 0; b = 1;
        } else if (d0 > 0) {
          a = 0; b = 1;  // leaves the surface on the wrong side at once
        } else {
          // Moves into the mode's side: bracket from a time where h is verifiably negative,
          // the cubic model's minimum or, failing that, halvings toward the start (h ~ d0 u).
          double um, vm;
          if (detail::CubicExtremum(h0, d0, h1, d1, false, &um, &vm) && substep_h(kind, um) <= 0) {
            a = um;
          }
          for (int k = 0; k < 8 && a < 0 && d0 < 0; ++k) {
            um = std::ldexp(0.5, -2 * k);
            if (substep_h(kind, um) < 0) a = um;
          }
          if (a >= 0) {
            b = 1;
          } else {
            reject_for_event = true;  // grazing: cannot tell; retry with a shorter step
          }
        }
      } else if (d0 > 0 && d1 < 0) {
        double um, vm;
        if (detail::CubicExtremum(h0, d0, h1, d1, true, &um, &vm) &&
            vm > -0.25 * std::max(std::abs(h0), std::abs(h1)) && substep_h(kind, um) > 0) {
          a = 0; b = um;  // two crossings inside the step: take the first
        }
      }
      if (b < 0 || a >= best_u) continue;
      // Illinois regula falsi on the true (re-stepped) event function. On the closed form the
      // rate is exact too: Newton steps inside the bracket, done once a step is below tolerance
      // (3-4 evaluations where regula falsi took 10-15).
      double fa = a == 0 ? h0 : substep_h(kind, a), fb = b == 1 ? h1 : substep_h(kind, b);
      int side = 0;
      const double tol = 4e-16 * std::max(1.0, tv);
      double u_newton = -1;
      for (int it = 0; it < 100 && (b - a) * h > tol; ++it) {
        double u = (fb - fa) != 0 ? b - fb * (b - a) / (fb - fa) : 0.5 * (a + b);
        if (u_newton > a && u_newton < b) u = u_newton;
        if (!(u > a && u < b)) u = 0.5 * (a + b);
        double rate = 0;
        const double fu = flow ? exact_h(kind, u, &rate) : substep_h(kind, u);
        if (fu > 0) {
          b = u; fb = fu;
          if (side == 1) fa *= 0.5;
          side = 1;
        } else {
          a = u; fa = fu;
          if (side == -1) fb *= 0.5;
          side = -1;
        }
        if (flow && rate != 0 && std::isfinite(rate)) {
          const double step = -fu / (rate * h);
          if (std::abs(step) * h <= tol) {
            b = std::clamp(u + step, a, b);  // the root to rounding; the event-time correction
            break;                           // below absorbs what is left of h there
          }
          u_newton = u + step;
        }
      }
      if (b < best_u) {
        best_u = b;
        best_kind = kind;
      }
    }
    if (reject_for_event && best_u > 1.0) {
      h *= 0.25;
      if (flow) cf_cap = h;  // the closed form's step is fixed: cap it until a step is taken
      ++stats.rejected;
      if (h < 1e-13 * std::max(1.0, tv)) return fail("cannot resolve a grazing contact", tv);
      continue;
    }

    if (best_u <= 1.0) {
      // Step to the event, then correct the event time by the implicit function theorem so that
      // derivatives carry d(t_event)/d(parameters): dt = -h(t*, s*) / h'(t*).
      const double hu = best_u * h;
      StepResult<T> q;
      if (flow) {
        q.s1 = exact_at(hu);
        q.f1 = Derivative(model, mode, Kinematics(profile, T(tv + hu)), q.s1);
        q.rhs = 1;
      } else {
        q = DormandPrinceStep(model, mode, profile, t, s, f, hu, opt.rtol, opt.atol_position,
                              opt.atol_velocity);
      }
      stats.rhs += q.rhs;
      const T tq = t + hu;
      const T g = EventFunction(best_kind, model, mode, Kinematics(profile, tq), q.s1);
      const double rate = detail::EventRate(best_kind, pv, mode, profile, ValueOf(tq),
                                            value_state(q.s1), value_state(q.f1));
      T te = tq;
      StateT<T> se = q.s1;
      if (rate != 0 && std::isfinite(rate)) {
        const T dt = -g / rate;
        te = tq + dt;
        se = {q.s1.x + q.f1.x * dt, q.s1.y + q.f1.y * dt, q.s1.vx + q.f1.vx * dt,
              q.s1.vy + q.f1.vy * dt};
      }
      const StateT<T> fe = Derivative(model, mode, Kinematics(profile, te), se);
      ++stats.rhs;
      const double tev = ValueOf(te);
      if (samples && sample_it != sample_times.end() && *sample_it <= tev) {
        // Interpolate toward the pre-event state at the fixed time value(t_e) (weights are plain).
        const T lag = te - T(tev);
        const StateT<T> sf{se.x - fe.x * lag, se.y - fe.y * lag, se.vx - fe.vx * lag,
                           se.vy - fe.vy * lag};
        emit_until(tev, t, s, f, T(tev), sf, fe, flow);
      }
      t = te;
      s = se;
      HandleEvent(best_kind, model, Kinematics(profile, t), &s, &mode, &stats.impacts);
      ++stats.events;
      ++stats.steps;
      if (flow) ++stats.closed_form_steps;
      if (opt.record_events) stats.log.push_back({tev, static_cast<int>(best_kind), mode});
      f = Derivative(model, mode, Kinematics(profile, t), s);
      ++stats.rhs;
      // Back to a time without derivatives: the state at the fixed time value(t_e) is
      // s+ - f+ (t_e - value(t_e)), which completes the saltation term -f+ dt_e/dp.
      const T shift = te - T(tev);
      s = {s.x - f.x * shift, s.y - f.y * shift, s.vx - f.vx * shift, s.vy - f.vy * shift};
      t = T(tev);
      if constexpr (!std::is_arithmetic_v<T>) {
        f = Derivative(model, mode, Kinematics(profile, t), s);  // k1 of the next step, shifted
        ++stats.rhs;
      }
      zero_time_events = best_u * h > 0 ? 0 : zero_time_events + 1;
      cf_cap = HUGE_VAL;
      continue;
    }

    // Accept the whole step.
    T t1 = t + h;
    if (lands) SetValue(&t1, t_stop);  // land exactly on the knot or the end
    const double t1v = ValueOf(t1);
    if (samples) emit_until(t1v, t, s, f, t1, r.s1, r.f1, flow);
    t = t1;
    s = r.s1;
    f = r.f1;
    ++stats.steps;
    zero_time_events = 0;
    cf_cap = HUGE_VAL;
    if (flow) {
      ++stats.closed_form_steps;
      if (std::is_same_v<T, double> && !lands) {
        // The next step starts where this one's closed form ended (h after its start; t1 is
        // t + h rounded, a difference of an ulp of t).
        continued = flow;
        continued_tau = h;
      }
      h = h_ctrl;
    } else {
      h *= std::min(5.0, std::max(0.2, 0.9 * std::pow(std::max(r.error, 1e-10), -0.2)));
    }
  }

  phase->t = t;
  phase->s = s;
  phase->mode = mode;
  phase->h = h;
  merge();
  return status;
}

}  // namespace detail

template <typename T>
SimulationStatus Advance(const ModelT<T>& model, const SpeedProfile& profile,
                         const IntegratorOptions& opt, PhaseT<T>* phase, double t_end,
                         const std::vector<double>& sample_times, std::vector<SampleT<T>>* samples,
                         SimulationStats* stats) {
  detail::SampleList<T> list{samples, &profile};
  return detail::AdvanceTo(model, profile, opt, phase, t_end, sample_times,
                           samples ? &list : nullptr, stats);
}

}  // namespace rubid
