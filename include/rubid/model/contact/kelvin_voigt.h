// Kelvin-Voigt contact (not in the paper; the law ROSS uses for rub): a spring Kc and a dashpot
// Cc in parallel behind the protrusion, N = max(0, Kc δ + Cc δ') for δ = y - d > 0, and Coulomb
// friction mu N as in Eq. (3). The stop lets go where N reaches 0, before δ does (Cc > 0).
#pragma once

#include "rubid/model/model.h"
#include "rubid/model/state.h"

namespace rubid::contact {

// The normal force the spring and dashpot would exert, Kc δ + Cc δ' (negative: they would pull).
template <typename T>
T KelvinVoigtForce(const ModelT<T>& p, const StateT<T>& s) {
  return p.Kc * (s.y - p.d) + p.Cc * s.vy;
}

// Adds the contact force on the shaft while in contact and not separated (mode.separated: the
// force would pull, N = 0, until it comes back or δ reaches 0). Friction as the piecewise law's.
template <typename T>
void AddKelvinVoigtForce(const ModelT<T>& p, const Mode& mode, const StateT<T>& s, T* fx, T* fy) {
  if (!mode.contact || mode.separated) return;
  const T n = KelvinVoigtForce(p, s);
  *fy -= n;
  *fx -= p.mu * n * double(mode.slip_sign);
}

}  // namespace rubid::contact
