// The store's column form of the features: each bin's features as a row of the reduced table
// (units in the column names), back again, and the full spectra as the store's table.
#pragma once

#include <string>
#include <vector>

#include "rubid/features/features.h"
#include "rubid/features/full_spectrum.h"
#include "rubid/measurements/sweep.h"

namespace rubid {

// The table of a sweep, in sweep order: speed_rpm, n_revs, pp_x_um, pp_y_um, mean_x_um,
// mean_y_um, amp_1x_x_um, phase_1x_x_deg, amp_1x_y_um, phase_1x_y_deg, amp_2x_x_um, amp_2x_y_um,
// amp_3x_x_um, amp_3x_y_um, amp_half_x_um, amp_half_y_um, amp_third_x_um, amp_third_y_um, period.
// Phases are unwrapped along the sweep (they may leave [0, 360)).
ReducedTable MakeReducedTable(const std::vector<Features>& bins);
// Back to features (SI, phases wrapped into [0, 360)). Fails naming a missing column.
bool FeaturesFromTable(const ReducedTable& table, std::vector<Features>* bins, std::string* error);

// The table of spectra computed per bin (all on one order grid), amplitudes to um.
FullSpectrumTable MakeFullSpectrumTable(const std::vector<FullSpectrum>& bins);

}  // namespace rubid
