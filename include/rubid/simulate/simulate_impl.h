// The integrator behind Advance() (integrator_impl.h, in named steps) and where it puts its
// samples. Included by simulate.cpp (double) and by any translation unit that needs another
// scalar (ceres::Jet) — see simulate.h.
#pragma once

#include <cmath>
#include <type_traits>
#include <vector>

#include "rubid/model/scalar.h"
#include "rubid/simulate/extrema.h"
#include "rubid/simulate/integrator_impl.h"
#include "rubid/simulate/linear_flow.h"
#include "rubid/simulate/simulate.h"

namespace rubid {
namespace detail {

// Where AdvanceTo() puts its samples. Advance(): SampleT records, with the shaft angle.
template <typename T>
struct SampleList {
  static constexpr bool kPositionsOnly = false;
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
  void Span(double, double, const StateT<T>&, const StateT<T>&, const StateT<T>&,
            const StateT<T>&, const LinearFlow*, const TaylorFlow<T>*) {}
};
// SampleRevolutions(): the positions only, straight into a record's x and y, sized beforehand
// (no SampleT records built and copied out: a slow sweep puts many samples per step).
// n counts the samples put, also any past the capacity (then not stored). With `extrema`
// (double only) every accepted step also goes there, for the trajectory's true extremes.
template <typename T>
struct PositionList {
  static constexpr bool kPositionsOnly = true;  // Put() ignores the velocities
  T* x;
  T* y;
  std::size_t capacity;
  std::size_t n = 0;
  Extrema* extrema = nullptr;
  void Span(double h, double omega, const StateT<T>& sa, const StateT<T>& fa,
            const StateT<T>& sb, const StateT<T>& fb, const LinearFlow* exact,
            const TaylorFlow<T>* series) {
    if constexpr (std::is_same_v<T, double>) {
      if (extrema) extrema->AddStep(h, omega, sa, fa, sb, fb, exact, series);
    }
  }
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
