// Piecewise-linear contact, Eq. (3): a linear spring Kc behind the protrusion at y = d, and Coulomb
// friction mu N opposing the slip of the shaft surface over the protrusion.
#pragma once

#include "rubid/model/model.h"
#include "rubid/model/state.h"

namespace rubid::contact {

// Adds the contact force on the shaft (N) while mode.contact. slip_sign is the sign of
// x' - omega Rs; the friction force on the shaft is -mu N slip_sign in x (Eq. 3's f = mu N while
// the spin dominates, as it always does on an RK-4: omega Rs ~ 0.8 m/s against |x'| ~ 0.05 m/s).
template <typename T>
void AddPiecewiseLinearForce(const ModelT<T>& p, const Mode& mode, const StateT<T>& s, T* fx,
                             T* fy) {
  if (!mode.contact) return;
  const T n = p.Kc * (s.y - p.d);  // Eq. (3)
  *fy -= n;
  *fx -= p.mu * n * double(mode.slip_sign);
}

}  // namespace rubid::contact
