// The trajectory's true extremes of x and y between samples, for pk-pk that does not depend on how
// densely a simulated sweep is sampled (a rubbing hold's contact peak is sharp: at 128 samples a
// revolution its sampled pk-pk is ~0.3 % low). Fed with every accepted step of the integrator.
#pragma once

#include <cmath>

#include "rubid/model/state.h"

namespace rubid {

class LinearFlow;
template <typename T>
class TaylorFlow;

// Running extremes over the steps seen. Each step is smooth between its ends (events end steps),
// so its extremes are the ends' values and the interior zeros of x' and y': found on the step's
// own dense output (the closed form or the Taylor series where the step had one, else the quintic
// Hermite of its ends,
// the interpolant the samples come from) and refined by bisection to the rounding of t.
struct Extrema {
  double min_x = HUGE_VAL, max_x = -HUGE_VAL;  // m
  double min_y = HUGE_VAL, max_y = -HUGE_VAL;  // m
  long steps = 0;                              // steps seen

  double pp_x() const { return max_x - min_x; }
  double pp_y() const { return max_y - min_y; }

  // A step from (sa, fa) to (sb, fb), h seconds long (fa, fb: the rates, y' and y''), at shaft
  // speed omega (rad/s). `exact`: the step's closed form, started at sa (At(tau) is the state tau
  // into the step), or null. `series`: the step's Taylor series (taylor_flow.h), or null.
  void AddStep(double h, double omega, const State& sa, const State& fa, const State& sb,
               const State& fb, const LinearFlow* exact,
               const TaylorFlow<double>* series = nullptr);
};

}  // namespace rubid
