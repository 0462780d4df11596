// The rotor's state (shaft-centre position and velocity) at one instant of a raw record, for a
// replay that starts where the record starts (the fit's start_state = "measured").
//
// Each probe channel is fitted by a local polynomial in time (least squares) over a short window
// around the instant, evaluated there with its first derivative, and the pair is rotated from the
// probe axes into the contact frame as the reduction does (reduce.h). A window of a quarter
// revolution and a cubic keep both the truncation error (a 1X orbit of amplitude A:
// ~A (w h)^4 / 280 in position, h the half window) and the noise (~1.5 sigma / sqrt(N) in
// position) well below a micrometre at RK-4 speeds and sampling rates; the error measured on
// simulated records is in docs/fit-config.md and tests/state_estimate_test.cpp.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "rubid/measurements/raw_record.h"

namespace rubid {

struct StateEstimateOptions {
  double window_revs = 0.25;  // window length, revolutions (centred on the instant when the
                              // record covers both sides; otherwise the window after it)
  int degree = 3;             // polynomial degree (>= 2: velocity needs curvature modelled)
  int min_samples = 12;       // fewer raw samples in the window: an error
  // The stop along the contact frame's y (the set clearance), m; NaN: unknown. A contact
  // reverses the velocity within a sample or two, which the polynomial cannot follow, so a window
  // with a sample at or past stop_y_m - stop_margin_noise x the noise gives way to the centred
  // window's half after the instant, else the half before, when that half has none.
  double stop_y_m = std::numeric_limits<double>::quiet_NaN();
  double stop_margin_noise = 3.0;
  bool IsValid(std::string* why) const;
};

// The estimate, SI, in the contact frame (x horizontal, y toward the protrusion).
// StateEstimate::side: where the window lies about the instant (the sign: after > 0, before < 0).
inline constexpr int kWindowCentred = 0, kWindowAfter = 1, kWindowBefore = -1, kWindowRecordStart = 2;

struct StateEstimate {
  double t_s = 0.0;                    // record time of the estimate, s
  double x_m = 0.0, y_m = 0.0;         // position, m
  double vx_m_per_s = 0.0, vy_m_per_s = 0.0;  // velocity, m/s
  // Standard errors propagated from the noise (the larger of the given probe noise and the fit's
  // residual rms), in the contact frame: the larger of the two axes.
  double sigma_position_m = 0.0;
  double sigma_velocity_m_per_s = 0.0;
  double residual_rms_m = 0.0;         // rms misfit of the polynomial, both probes
  int samples = 0;                     // raw samples per probe in the window
  // The window (kWindow*): centred on t_s, its half after or before t_s, or a whole window after
  // t_s (the record's start).
  int side = 0;
  bool touches_stop = false;  // the window has a sample at the stop (StateEstimateOptions)
};

// Estimates the state at record time t_s. period_s: the revolution's duration there (sets the
// window); probe angles as ReduceOptions; noise_m: probe noise rms (0: unknown, the residual rms
// is used). Fails, naming the time, when the raw samples do not cover the window.
bool EstimateState(const RawRecord& raw, double t_s, double period_s, double probe_angle_x_deg,
                   double probe_angle_y_deg, double noise_m, const StateEstimateOptions& options,
                   StateEstimate* out, std::string* error);

// Where the record starts on a periodic orbit (settled: the same revolution over and over), a
// far better estimate: the samples of the first `revs` revolutions folded onto one revolution
// (shaft angle from the marks, linear in time between them) and fitted by the same cubic, in the
// angle, over the same window centred on the mark (the ends of revolutions supply the samples
// before it). revs times the samples and a centred window: at a record's first sample about
// 2 sqrt(revs) x smaller a velocity error than EstimateState's window after the mark. Accepted
// only when the folded samples fit within `tolerance` x the noise (the larger of noise_m and the
// local cubic's residual rms at the mark, which sees the noise and the cubic's own misfit but not
// the periodicity): a transient, a jump or a sub-harmonic fails that, and the caller falls back
// to EstimateState. Returns false with the reason in *why when not accepted.
struct PeriodicStateOptions {
  int revs = 4;             // revolutions folded (the speed drifts over more on a ramp)
  double tolerance = 1.2;   // accepted residual rms, x the noise
  StateEstimateOptions local;  // window (revolutions of shaft angle) and degree
  bool IsValid(std::string* why) const;
};
bool EstimatePeriodicState(const RawRecord& raw, const std::vector<double>& marks,
                           double probe_angle_x_deg, double probe_angle_y_deg, double noise_m,
                           const PeriodicStateOptions& options, StateEstimate* out,
                           std::string* why);

}  // namespace rubid
