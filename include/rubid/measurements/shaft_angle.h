// Shaft angle from all keyphasor marks at once: a smooth fit of the mark times against the
// revolution number, t(n) with theta(t(n)) = 2 pi n, for every revolution of a record.
//
// A detected mark jitters: a TTL keyphasor sampled with the probes puts each edge on the sample
// grid, off by up to half a sample (uniform: Delta t / sqrt(12) rms, 70 us at 4096 Hz). The
// shaft's angle does not jitter. The curve is fitted as the angle against time, n(t) (the same
// curve; a mark's timing error e becomes an angle error e dn/dt, weighted accordingly), by a
// penalised cubic B-spline in t (P-spline: GSL gsl_bspline with uniform knots, roughness penalty
// on third differences of the coefficients, weight by generalised cross-validation,
// gsl_multifit_linear_gcv). Fitting n(t) rather than t(n) puts exactly the rig's profiles in the
// penalty's null space: a constant speed and a constant angular acceleration (a steady ramp) are
// quadratics n(t) and cost nothing, so the penalty only removes jitter. (t(n) of a ramp is a
// square root, and a penalty on it bends the ramp: 12 us rms against 2.8 us on a quantised 50 s ramp.)
// Where the speed profile changes (dwell -> ramp, ramp -> hold) omega(t) has a kink: n(t) keeps
// its slope but its curvature jumps. Such breaks are found from the data (a changepoint scan of
// the penalised cost, accepted only when adding the break lowers it significantly) and allowed by
// an unpenalised (t - t_b)_+^2 term each. Marks interpolated over missing pulses take no part in
// the fit and get the estimate.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace rubid {

struct ShaftAngleOptions {
  // Raw sample interval, s: the expected quantisation rms is this over sqrt(12) (0: unknown).
  double sample_interval_s = 0.0;
  // B-spline knot spacing, revolutions; widened where a record would need more than
  // max_coefficients (the penalty, not the knots, sets the smoothness).
  double knot_spacing_revs = 8.0;
  int max_coefficients = 200;
  int max_breaks = 6;              // breaks in the speed profile looked for at most
  // A break is accepted when it lowers the penalised cost by this much, in units of the
  // residual variance (a chi2 with one degree of freedom, scanned over every revolution).
  double break_threshold = 30.0;
  double min_break_spacing_revs = 8.0;  // breaks this far at least from each other and the ends
  // Lower limit of the residual rms used for the break test, s (noise-free marks would
  // otherwise turn spline approximation errors of 1e-10 s into "significant" breaks).
  double noise_floor_s = 1e-8;
  bool IsValid(std::string* why) const;
};

struct ShaftAngle {
  std::vector<double> start_s;         // estimated mark of every revolution, s (as many as given)
  std::vector<std::uint8_t> detected;  // per mark: 1 detected, 0 interpolated (not fitted)
  std::vector<double> residual_s;      // per mark: given - estimated, s (0 where not detected)
  double residual_rms_s = 0.0;         // rms of the residuals of the detected marks, s
  double expected_rms_s = 0.0;         // sample_interval_s / sqrt(12), s (0: unknown)
  std::vector<double> breaks_rev;      // revolution numbers (fractional) of the breaks found
  double lambda = 0.0;                 // penalty weight chosen by GCV (GSL lambda; weighted revolutions)
  int coefficients = 0;                // B-spline coefficients used
};

// Estimates every mark from the detected ones. marks_s: keyphasor marks (revolutions + 1,
// increasing), revolution n spanning [marks_s[n], marks_s[n + 1]); detected: per mark, 0 for
// marks interpolated over a missing pulse (empty: all detected). Fails (with a message) on
// fewer than 5 detected marks or marks that do not increase.
bool EstimateShaftAngle(const std::vector<double>& marks_s,
                        const std::vector<std::uint8_t>& detected,
                        const ShaftAngleOptions& options, ShaftAngle* out, std::string* error);

// Which marks of a revolution list (Revolutions::start_s and used, or the store's) were detected:
// the keyphasor splits a revolution that spans missing pulses into equal parts, all unused, so a
// mark between two unused revolutions at exactly equal spacing was interpolated.
std::vector<std::uint8_t> DetectedMarks(const std::vector<double>& start_s,
                                        const std::vector<std::uint8_t>& used);

}  // namespace rubid
