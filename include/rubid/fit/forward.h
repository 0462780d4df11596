// The model side of a fit: a sweep replayed as it was recorded. The speed follows the measured
// keyphasor marks revolution by revolution (so a run-up keeps its measured profile and a stepped
// sweep its steps), the motion starts as the record does, and each bin's features come from the
// same revolutions as the measured bin's, through the same feature code.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "rubid/features/features.h"
#include "rubid/features/full_spectrum.h"
#include "rubid/fit/fit_data.h"
#include "rubid/model/model.h"
#include "rubid/simulate/simulate.h"
#include "rubid/model/state.h"
#include "rubid/simulate/sweep.h"

namespace rubid {

// Integrator defaults for fitting: loose enough for many simulations per second, tight enough
// that the integration error (rtol x amplitude, ~1e-5 um) sits far below probe noise.
IntegratorOptions FitIntegratorOptions();

// Which keyphasor marks the model's speed follows (fit config `simulation.marks`).
enum class MarkSource {
  kSpline,          // the shaft-angle estimate from all marks (measurements/shaft_angle.h); the
                    // loader puts it in FitSweep::rev_start_s, the replay uses that as it is
  kLocalQuadratic,  // the detected marks smoothed in the replay by SmoothMarks(smooth_marks_revs)
  kDetected,        // the detected marks as they are
};
std::string_view MarkSourceName(MarkSource m);           // "spline", "local-quadratic", "detected"
bool ParseMarkSource(std::string_view text, MarkSource* m);

// Multiple shooting (fit config `simulation.shooting`): kBins restarts the replay at each bin
// from the record's own state there (FitSweep::shooting, estimated from the raw channels as the
// measured start is), so that a bin is replayed on the branch the record is on even where the
// continuous replay drifts off it (chaotic rubbing, a shaft floating in the dead band, a jump).
// The states are data: each bin's replay starts with no parameter derivatives. kPolish: the
// multistart's starts replay continuously and everything after them shoots (the best start's
// polish, the scans, the intervals, the restarts): the starts' far points find the basin on
// the continuous cost, whose shooting twin has more shallow minima far from the truth.
enum class Shooting { kOff, kBins, kPolish };
std::string_view ShootingName(Shooting s);               // "off", "bins", "polish"
bool ParseShooting(std::string_view text, Shooting* s);

struct ForwardOptions {
  // rest, or the linear steady state at the first speed (then settle_revs there); kMeasured:
  // the sweep's initial_state at t = 0, no settling (a sweep without one: as kLinear).
  StartState start = StartState::kLinear;
  int settle_revs = 40;         // revolutions at the first speed before the record starts
  int samples_per_rev = 0;      // model samples per revolution; 0 = the sweep's own
  int orbit_revs = 0;           // keep the last revolutions of each bin's samples (for output)
  bool full_spectrum = false;   // each bin's full spectrum (T = double only; for output)
  // The marks the model's speed follows. A detected mark jitters (the bundled records: 3.2 us rms about the spline;
  // a TTL keyphasor sampled at 4096 Hz: 70 us); the shaft's speed does not, and rubbing bins are
  // sensitive to it.
  MarkSource marks = MarkSource::kSpline;
  // kLocalQuadratic: the marks smoothed by a local quadratic over this many revolutions (odd;
  // 0 or 1: the marks as they are).
  int smooth_marks_revs = 9;
  // Chaotic motion makes trajectory derivatives grow without bound (a Lyapunov exponent > 0):
  // exact, but useless for a Gauss-Newton step. Where a bin ends with a state sensitivity above
  // this (|d state / d u| over the orbit's size, u the fitting coordinate), the bin's feature
  // derivatives are dropped (zero Jacobian rows) and the state's are restarted from zero.
  // 0 = never: derivatives exact everywhere. Regular motion stays below 10-20 (|d/du| of the
  // orbit about its own size; a transient after the settle reached 15); chaotic motion passes
  // 100 within a bin or two. On the bundled sweeps 100 rather than 1000 let the solver move
  // beta by 30 deg instead of stalling on the rubbing bins' erratic derivatives.
  double sensitivity_limit = 100.0;
  // kBins: each bin replayed from its measured state, shooting_lead_revs revolutions before its
  // first one (so that the estimate's error decays before the bin's revolutions count); a bin
  // without a measured state (no raw channels, too short a record) continues the replay.
  Shooting shooting = Shooting::kOff;
  int shooting_lead_revs = 0;
  // > 0: a bin restarts only where the replay has left the record there: its state at the node
  // more than this many of the estimate's standard errors away from the measured one (the larger
  // of |position error| / sigma_position and |velocity error| / sigma_velocity, compared at the
  // node's mark; a node whose mark the replay has already passed, inside a lead, restarts
  // always). 0: every bin restarts. The standard errors come from the probe noise alone and
  // miss the local cubic's misfit where contacts fall in its window: on a clean record
  // (docs/fit-config.md, "Multiple shooting") 5 still restarted rubbing bins the continuous
  // replay followed, and made them worse; 20 did not.
  double shooting_tolerance = 20.0;
  IntegratorOptions integrator = FitIntegratorOptions();
  FeatureOptions features;
  bool IsValid(std::string* why) const;
};

// The Jeffcott steady state of the linear rotor at speed omega (rad/s) and shaft angle theta
// (rad), templated so that a fit carries its derivative with respect to e, beta, m, c, k.
template <typename T>
StateT<T> LinearSteadyStateT(const ModelT<T>& model, double omega, double theta);

template <typename T>
struct ForwardResultT {
  std::vector<FeaturesT<T>> features;           // one per bin, in bin order
  std::vector<SynchronousRecordT<T>> orbits;    // per bin the last orbit_revs revolutions
  std::vector<FullSpectrum> spectra;            // per bin, when full_spectrum (T = double)
  std::vector<bool> derivatives_dropped;        // per bin: sensitivity_limit was exceeded
  int derivative_restarts = 0;                  // times the state's derivatives were restarted
  int shooting_restarts = 0;                    // bins restarted from their measured state
  SimulationStats stats;
};
using ForwardResult = ForwardResultT<double>;

// The marks the model runs on: a local quadratic least-squares fit of t_n against n over
// `window` revolutions (the ends use the nearest full window).
std::vector<double> SmoothMarks(const std::vector<double>& marks, int window);

// Whether the replay of this sweep starts from its measured state (kMeasured and the sweep has
// one); otherwise it starts from options.start (kMeasured: kLinear) and settles.
bool StartsMeasured(const ForwardOptions& options, const FitSweep& sweep);

// Whether the replay restarts each bin from its measured state (kBins or kPolish, and the sweep
// has one node per bin: FitSweep::shooting).
bool Shoots(const ForwardOptions& options, const FitSweep& sweep);

// Replays the sweep with the model (the model's d is used as it is: set it to the clearance).
// Fails (never throws) with a message naming the sweep.
template <typename T>
SimulationStatus SimulateSweep(const ModelT<T>& model, const FitSweep& sweep,
                               const ForwardOptions& options, ForwardResultT<T>* result);

}  // namespace rubid
