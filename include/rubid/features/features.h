// Response features a gap-sensor user reads, computed by one code path for simulated and
// measured records alike: direct pk-pk, orbit centre, 1X amplitude and Bently phase lag,
// 2X/3X and 1/2X, 1/3X, and the period of the motion from the keyphasor samples.
//
// Input is revolution-synchronous (order-tracked): each revolution sampled at S equally spaced
// shaft angles, the first at the keyphasor mark (theta = 2 pi n). The simulator samples this
// way directly; measured records are resampled keyphasor to keyphasor.
//
// Templated on the scalar (double or ceres::Jet) so that a fit gets derivatives of features.
#pragma once

#include <string>
#include <vector>

namespace rubid {

template <typename T>
struct SynchronousRecordT {
  int samples_per_rev = 0;
  std::vector<T> x, y;        // m, revolution-major: sample j of revolution n at n*S + j
  std::vector<double> rpm;    // speed of each revolution, rpm
  int revs() const { return samples_per_rev > 0 ? static_cast<int>(x.size()) / samples_per_rev : 0; }
};
using SynchronousRecord = SynchronousRecordT<double>;

struct FeatureOptions {
  bool refine_peaks = true;        // pk-pk from a parabola through the extreme sample and its neighbours
  int max_period = 8;              // longest period (revolutions) the classifier tries
  double period_tolerance = 1e-3;  // relative to the larger pk-pk: keyphasor samples this close repeat
  double period_noise_m = 0.0;     // measured records: add this (m) to the repeat tolerance
  bool IsValid(std::string* why) const;
};

template <typename T>
struct FeaturesT {
  double speed_rpm = 0.0;  // mean speed of the revolutions used, rpm
  int n_revs = 0;          // revolutions used
  T pp_x{0.0}, pp_y{0.0};            // direct pk-pk (max - min), m
  T mean_x{0.0}, mean_y{0.0};        // orbit centre, m
  T amp_1x_x{0.0}, amp_1x_y{0.0};    // 1X amplitude, pk-pk, m
  T phase_1x_x{0.0}, phase_1x_y{0.0};  // 1X phase lag, Bently convention, deg in [0, 360)
  T amp_2x_x{0.0}, amp_2x_y{0.0};    // 2X, pk-pk, m
  T amp_3x_x{0.0}, amp_3x_y{0.0};    // 3X, pk-pk, m
  T amp_half_x{0.0}, amp_half_y{0.0};    // 1/2X, pk-pk, m
  T amp_third_x{0.0}, amp_third_y{0.0};  // 1/3X, pk-pk, m
  int period = 0;  // revolutions per repeat of the motion: 1, 2, 3, ...; 0 = not periodic
};
using Features = FeaturesT<double>;

// Extracts the features of a whole record. The DFT quantities use the largest whole multiple of
// 6 revolutions (the last ones), so 1/2X and 1/3X fall on bins; with fewer than 6 revolutions
// they use all revolutions and 1/2X, 1/3X are 0 unless the count allows them. Orders at or above
// the Nyquist bin (q >= S/2) are 0. pk-pk and mean use every sample of the record.
// Period: over the keyphasor samples z_n = (x, y) of the DFT's revolutions, the smallest p that
// repeats, |z_{n+p} - z_n| <= period_tolerance * max(pp_x, pp_y) + period_noise_m for every n;
// p is tried only if those revolutions number at least 2p (each dot of a cycle seen to repeat).
// Throws std::invalid_argument if x, y, rpm do not form whole revolutions (or are empty).
template <typename T>
FeaturesT<T> ExtractFeatures(const SynchronousRecordT<T>& record, const FeatureOptions& options);

// Unwraps a sequence of phases (deg) so that consecutive values differ by less than 180 deg.
void UnwrapPhaseDeg(std::vector<double>* phase_deg);

// AC part of an orbit over revolutions [first, first + count): x - mean, y - mean, m,
// and the keyphasor dots (sample 0 of each revolution). Throws std::out_of_range for a range
// outside the record.
struct Orbit {
  double speed_rpm = 0.0;
  std::vector<double> x, y;          // AC part, m
  std::vector<double> dot_x, dot_y;  // keyphasor dots, AC part, m
};
Orbit ExtractOrbit(const SynchronousRecord& record, int first, int count);

}  // namespace rubid

#include "rubid/features/features_impl.h"
