// Hunt-Crossley contact (not in the paper; the third candidate of the ranking): Hertzian stiffness
// with damping that grows with the indentation, N = Kh δ^1.5 (1 + 1.5 α δ'), never pulling.
// α links to restitution: ν ≈ 1 - α v_impact for small α v_impact (tested).
#pragma once

#include <cmath>

#include "rubid/model/model.h"
#include "rubid/model/state.h"

namespace rubid::contact {

// Damping factor 1 + 1.5 α δ'; the force is clipped at the event where it turns negative.
template <typename T>
T HuntCrossleyFactor(const ModelT<T>& p, const StateT<T>& s) {
  return 1.0 + 1.5 * p.hc_alpha * s.vy;
}

template <typename T>
void AddHuntCrossleyForce(const ModelT<T>& p, const Mode& mode, const StateT<T>& s, T* fx, T* fy) {
  if (!mode.contact || mode.separated) return;
  using std::pow;
  using std::sqrt;
  const T delta = s.y - p.d;
  if (!(delta > 0.0)) return;  // on the surface: N = 0 and dN/dδ = 0 (sqrt'(0) would be NaN)
  const T n = p.Kh * delta * sqrt(delta) * HuntCrossleyFactor(p, s);
  *fy -= n;
  *fx -= p.mu * n * double(mode.slip_sign);
}

}  // namespace rubid::contact
