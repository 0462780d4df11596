// The data side of a fit: one measured sweep as the identification sees it — where it came from,
// the rig it was taken on, its keyphasor marks, which revolutions make each speed bin, and the
// features measured per bin. Filled from the measurement store (load.h) or, in tests, in memory.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rubid/features/features.h"
#include "rubid/features/full_spectrum.h"

namespace rubid {

// How much a bin's motion varies from one revolution to the next beyond a slow drift: the
// rms second difference of per-revolution values over sqrt(6) (the scatter of one value).
struct BinScatter {
  double pp_x = 0.0, pp_y = 0.0;    // per-revolution pk-pk, m
  double v1x_x = 0.0, v1x_y = 0.0;  // per-revolution 1X vector (zero-pk), m
  int revs = 0;                     // revolutions it was computed from (>= 3 for a value)
  // Whether the bin is stationary: the change of per-revolution pk-pk across the bin (a
  // straight-line fit, last minus first revolution), m; and the revolution farthest from the
  // bin's median pk-pk (a probe spike), its distance in m and its robust spread (1.4826 MAD).
  double pp_trend_x = 0.0, pp_trend_y = 0.0;
  double pp_outlier = 0.0, pp_spread = 0.0;
  int outlier_rev = -1;             // index within the bin of that revolution
};
BinScatter RevolutionScatter(const SynchronousRecord& bin);

// The rotor's state at the replay's t = 0 (the record's first keyphasor mark, smoothed as the
// replay smooths the marks), estimated from the raw channels (MeasuredStart in load.h). SI, in the
// contact frame, positions as the reduction left them (from the probes' zero, minus the slow-roll
// runout where the store compensated it): see docs/fit-config.md, "Measured start". It is data:
// the replay's start carries no parameter derivatives.
struct InitialState {
  double t_s = 0.0;                           // record time of the estimate, s
  double x_m = 0.0, y_m = 0.0;                // position, m
  double vx_m_per_s = 0.0, vy_m_per_s = 0.0;  // velocity, m/s
  double sigma_position_m = 0.0;              // standard errors from the probe noise, m
  double sigma_velocity_m_per_s = 0.0;        // and m/s
  bool periodic = false;  // from the first revolutions' Fourier series (the record starts
                          // settled), else from the local cubic at the mark
};

struct FitSweep {
  std::string file;            // measurement store it was read from ("" when built in memory)
  std::string name;            // sweep name, unique within a fit
  bool synthetic = false;      // made by rubid, not recorded on a rig
  double clearance_m = 1e-4;   // set clearance to the protrusion, m (the model's d)
  bool down = false;           // speed falling (a run-down or a down-stepped sweep)
  double rig_m_kg = 1.25;      // rig values the model uses unless m, c, k are set or fitted
  double rig_c_kg_per_s = 8.5;
  double rig_k_N_per_m = 35000.0;
  int samples_per_rev = 128;   // shaft-synchronous samples per revolution of the reduction
  double bin_rpm = 10.0;       // speed-bin width of the reduction, rpm
  std::vector<double> rev_start_s;         // keyphasor marks, s (one more than revolutions)
  std::vector<std::vector<int>> bins;      // record revolutions of each bin, increasing
  std::vector<Features> measured;          // per bin, SI, phases in [0, 360) deg
  double noise_m = 0.0;        // probe noise, m rms, estimated from the record (0: unknown)
  // Revolution-to-revolution scatter of each bin's measured motion (RevolutionScatter), from
  // the raw channels; empty when the store has none. Rubbing that never settles (chaos) makes
  // a bin's pk-pk a noisy statistic: sigma "auto" takes this into account.
  std::vector<BinScatter> scatter;
  // Per bin (empty: none flagged): why the bin is not stationary ("" when it is: a start
  // transient, an amplitude trend, a speed that dwells or reverses, a probe spike) and the
  // factor its sigmas are multiplied by (1: none). Set by SelectBins (bin_selection.h).
  std::vector<std::string> bin_flags;
  std::vector<double> bin_sigma_factor;
  // Bins taken out of the fit (speed_range, exclude, or non-stationary with "exclude"): the
  // replay still runs through their revolutions; the report lists them.
  struct LeftOutBin {
    double speed_rpm = 0.0;
    int first_rev = 0, revs = 0;
    std::string reason;
  };
  std::vector<LeftOutBin> left_out;
  std::vector<int> orbit_bins;             // bins whose orbits the output shows
  std::vector<SynchronousRecord> measured_orbits;  // their measured revolutions (empty: no raw)
  // Per bin, the measured full spectrum (for fit.h5 and the report): the store's, else computed
  // from the raw channels; empty when there is neither.
  std::vector<FullSpectrum> measured_spectra;
  // The record's own start, for start_state = "measured" (none without raw channels: the
  // replay then falls back to the linear steady state and settle_revs).
  std::optional<InitialState> initial_state;
  std::string initial_state_note;  // why there is none (no raw channels, too short a record)
  // Multiple shooting (simulation.shooting = "bins"): per bin, the record's state at the mark of
  // revolution `rev` (the bin's first, or shooting_lead_revs before it), estimated as
  // initial_state is; empty when shooting is off or the store has no raw channels. A node
  // without a state (the raw samples do not cover it) lets the replay run on into its bin.
  struct ShootingNode {
    int rev = 0;
    std::optional<InitialState> state;
  };
  std::vector<ShootingNode> shooting;
  std::string shooting_note;  // why some or all bins have no measured state ("" when all have)

  int revolutions() const { return static_cast<int>(rev_start_s.size()) - 1; }
  // Marks increasing, bins non-empty and inside the record, one measured entry per bin.
  bool IsValid(std::string* why) const;
};

std::string_view DirectionName(const FitSweep& sweep);  // "up" or "down"

// How the reduction grouped revolutions into speed bins (the store does not list them, so the
// fit derives them the same way: see ReduceTracked in src/measurements/reduce.cpp).
struct BinningOptions {
  double bin_rpm = 10.0;        // bin width, rpm; bins centred on multiples of it
  int speed_smoothing_revs = 5; // centred moving mean of this many used revolutions' speeds
  int min_revs_per_bin = 3;     // bins with fewer revolutions are dropped
  bool down = false;            // bins in falling speed order
  bool IsValid(std::string* why) const;
};

// The bins of the reduction: used revolutions (used[n] != 0; empty = all) grouped by the rounded
// smoothed speed, each bin's revolutions increasing, bins in sweep order.
std::vector<std::vector<int>> BinLikeReduction(const std::vector<double>& rev_start_s,
                                               const std::vector<std::uint8_t>& used,
                                               const BinningOptions& options);

// Mean speed of the given revolutions, rpm (60 / duration, averaged).
double MeanRpm(const std::vector<double>& rev_start_s, const std::vector<int>& revs);

}  // namespace rubid
