// Rebound contact, Eq. (4): an impact at y = d reverses the normal velocity with restitution ν,
// optionally with the Coulomb friction impulse; slow impacts stick the shaft on the stop.
#pragma once

#include <cmath>

#include "rubid/model/model.h"
#include "rubid/model/state.h"

namespace rubid::contact {

// Applies the impact map at y = d with y' > 0 (Eq. 4: y'+ = -ν y'-) and the optional friction
// impulse Δx' = -μ (1 + ν) |y'-| sign(slip). Returns true when the shaft sticks to the stop: the
// impact is slower than stick_velocity (or ν = 0) while the free-flight force presses it on.
// Sticking ends an accumulation of ever smaller impacts instead of chattering forever.
template <typename T>
bool ApplyReboundImpact(const ModelT<T>& p, const T& slip, const T& free_force_y, StateT<T>* s) {
  const T vin = s->vy;
  if (p.rebound_friction) {
    const double sgn = slip > 0.0 ? 1.0 : -1.0;
    s->vx -= p.mu * (1.0 + p.nu) * vin * sgn;
  }
  s->vy = -p.nu * vin;  // Eq. (4)
  s->y = p.d;
  const bool slow = vin < p.stick_velocity || p.nu == 0.0;
  if (slow && free_force_y > 0.0) {
    s->vy = T(0.0);
    return true;
  }
  return false;
}

// While stuck the stop carries the normal load N = free-flight force in y (>= 0), and friction
// mu N acts in x when rebound_friction is on.
template <typename T>
void AddStuckForce(const ModelT<T>& p, const Mode& mode, const T& free_force_y, T* fx, T* fy) {
  if (!mode.stuck) return;
  *fy -= free_force_y;  // y'' = 0 on the stop
  if (p.rebound_friction) *fx -= p.mu * free_force_y * double(mode.slip_sign);
}

}  // namespace rubid::contact
