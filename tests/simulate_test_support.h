// Shared by the derivative tests of the simulator: tight integration and the end state after a
// number of revolutions at constant speed.
#pragma once

#include <gtest/gtest.h>

#include <vector>

#include "rubid/simulate/simulate_impl.h"

namespace rubid::test {

// Tolerances far below anything a derivative check resolves.
inline IntegratorOptions TightOptions(bool closed_form = true) {
  IntegratorOptions o;
  o.rtol = 1e-13;
  o.atol_position = 1e-22;
  o.atol_velocity = 1e-20;
  o.closed_form = closed_form;
  return o;
}

// End state (x, y, x', y') after `revs` revolutions at rpm from s0 (in the consistent mode).
template <typename T>
StateT<T> EndState(const ModelT<T>& model, const State& s0, double rpm, double revs,
                   const IntegratorOptions& options, SimulationStats* stats) {
  const SpeedProfile profile = SpeedProfile::Constant(rpm);
  PhaseT<T> ph;
  ph.s = {T(s0.x), T(s0.y), T(s0.vx), T(s0.vy)};
  ph.mode = ConsistentMode(model, profile, 0.0, ph.s);
  std::vector<SampleT<T>>* none = nullptr;
  const auto st = Advance(model, profile, options, &ph, revs * 60.0 / rpm, {}, none, stats);
  EXPECT_TRUE(st.ok) << st.message;
  return ph.s;
}

}  // namespace rubid::test
