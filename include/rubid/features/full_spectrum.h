// Full spectrum of an x-y probe pair (Bently's full spectrum): the DFT of the complex signal
// z = x + i y over whole revolutions, split into forward (+, with the rotation, +x toward +y)
// and reverse (-) components. A rub shows as reverse components (reverse 1X, reverse 1/2X) and
// as 2X; an unbalance alone is forward 1X.
//
// Input is revolution-synchronous (features.h), so order q falls on DFT bin q * N for N
// revolutions. The window is rectangular over the whole revolutions used (synchronous sampling
// needs no taper: every order k / N is periodic in the window, no leakage between orders).
#pragma once

#include <string>
#include <vector>

#include "rubid/features/features.h"

namespace rubid {

struct FullSpectrumOptions {
  int orders_per_x = 6;   // grid step 1 / orders_per_x orders (6: 1/6X, 1/3X, 1/2X, ... fall on it)
  double max_order = 4.0; // largest |order| on the grid, X
  bool IsValid(std::string* why) const;
};

// The signed orders of the grid: -max..-1/n, +1/n..+max in steps of 1/n (order 0, the orbit
// centre, is left out: the shaft centreline plot shows it).
std::vector<double> FullSpectrumOrders(const FullSpectrumOptions& options);

struct FullSpectrum {
  double speed_rpm = 0.0;
  int n_revs = 0;                // revolutions in the DFT window (a multiple of orders_per_x)
  std::vector<double> order;     // signed order, X (FullSpectrumOrders)
  // Amplitude of each circular component, pk-pk (its diameter: 2 |Z_q|), m. An x-only motion
  // of pk-pk A at 1X is +1X and -1X of A / 2 each; a forward circle of pk-pk A is +1X of A.
  // NaN where the order is not on the window's bins or at or above the Nyquist order (S / 2).
  std::vector<double> amp_pp;
  // Phase of each component at the keyphasor mark, deg: z_q(t) = |Z_q| exp(i (q theta + phase)).
  std::vector<double> phase_deg;
};

// The full spectrum of a record over its last whole multiple of orders_per_x revolutions (fewer
// than orders_per_x revolutions: all of them; orders not on their bins are NaN). Throws
// std::invalid_argument for a record that is not whole revolutions, or invalid options.
FullSpectrum ComputeFullSpectrum(const SynchronousRecord& record,
                                 const FullSpectrumOptions& options = {});

}  // namespace rubid
