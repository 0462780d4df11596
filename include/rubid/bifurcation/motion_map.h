// The motion map: a grid of speed (or a second parameter at a fixed speed) x one model
// parameter, each cell classified by the motion a stepped sweep settles on there — no contact,
// period n, quasi-periodic or chaotic — with its pk-pk, as in the paper's Fig. 7-9 read as a
// bifurcation picture. Every column (one parameter value) is swept up from rest at the lowest
// speed and then down from the top's settled state, so that where two attractors coexist the
// two directions show different cells (the hysteresis).
//
// Classification (docs/map.md): the keyphasor (Poincare) section of the measured revolutions
// repeats with period n to FeatureOptions::period_tolerance -> period n (no contact when no
// contact event falls in the measured revolutions); otherwise the largest Lyapunov exponent
// through the events decides: above chaotic_lle_per_rev chaotic, within +-quasi_lle_per_rev of 0
// quasi-periodic, below it (a stable but long or still settling motion) not settled.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <string_view>
#include <vector>

#include "rubid/model/model.h"
#include "rubid/simulate/sweep.h"

namespace rubid {

struct MotionMapOptions {
  // The stepped axis: "speed" (from_rpm..to_rpm), or a model parameter stepped from swept_from
  // to swept_to at the constant speed fixed_rpm (a map of two parameters).
  std::string swept = "speed";
  double from_rpm = 1200;  // lowest speed, rpm
  double to_rpm = 2000;    // highest speed, rpm
  double step_rpm = 10;    // speed step, rpm (the last speed is the last whole step <= to_rpm)
  double swept_from = 0.0, swept_to = 0.0, swept_step = 0.0;  // swept parameter: SI, ascending
  double fixed_rpm = 1600;  // swept parameter: the speed of every hold, rpm
  std::string parameter = "d";  // model parameter of the other axis (FindParameter names)
  double param_from = 0.05e-3;  // first value, SI (the parameter's unit, ParameterUnit)
  double param_to = 0.5e-3;     // last value, SI
  int param_count = 20;         // values, evenly spaced, ends included (1: param_from only)
  // Each hold: settle, then measure (the section and pk-pk); sweep.features.period_tolerance is
  // the section's repeat tolerance, sweep.features.max_period the longest period tried.
  SweepOptions sweep;
  int lle_revs = 200;            // non-periodic cells: revolutions of the Lyapunov estimate
  int lle_transient_revs = 20;   // of those, the first ones let the tangent vector align (not averaged)
  double chaotic_lle_per_rev = 0.02;  // LLE above this (1/rev, natural log): chaotic
  double quasi_lle_per_rev = 0.02;    // |LLE| within this: quasi-periodic
  // The estimate stops early, after this many averaged revolutions, once it lies beyond
  // lle_early_factor times the thresholds (clearly chaotic or clearly contracting); 0: never.
  int lle_early_revs = 50;
  double lle_early_factor = 5.0;  // -
  int threads = 1;  // worker threads over the columns; results do not depend on it
  bool IsValid(std::string* why) const;
};

enum class MotionType {
  kNoContact,      // no contact event in the measured revolutions (period 1; with a dead band
                   // possibly another period, in `period`)
  kPeriodic,       // rubbing, the section repeats with period n
  kQuasiPeriodic,  // section does not repeat, LLE about 0
  kChaotic,        // LLE > chaotic_lle_per_rev
  kNotSettled,     // section does not repeat yet LLE clearly negative (period > max_period, or
                   // a transient slower than the settle)
  kFailed,         // the simulation failed (message says where and why)
};

// "no-contact", "period-<n>" (period-1, period-2, ...), "quasi-periodic", "chaotic",
// "not-settled", "failed".
std::string MotionName(MotionType type, int period);
// The category alone: "period-n" for kPeriodic.
std::string_view MotionCategory(MotionType type);

struct MotionCell {
  MotionType motion = MotionType::kFailed;
  int period = 0;            // revolutions per repeat of the section; 0 when not periodic
  double speed_rpm = 0.0;    // the hold's speed, rpm
  double pp_x = 0.0, pp_y = 0.0;  // direct pk-pk of the measured revolutions, m (as SteppedSweep)
  // Largest Lyapunov exponent, 1/rev: periodic cells (1/n) log of the largest |Floquet
  // multiplier| of the n-revolution map; others the tangent-vector average over lle_revs.
  double lle_per_rev = 0.0;
  long contact_events = 0;   // contact events (entry, exit, impact, slip, stick) in the measured revolutions
  std::string message;       // kFailed: what failed, where
};

struct MotionMap {
  std::string parameter;            // the second axis' parameter name
  std::string swept = "speed";      // the stepped axis: "speed" or a parameter name
  std::vector<double> swept_values;  // the stepped axis, ascending: speeds (rpm) or the swept parameter (SI)
  std::vector<double> values;       // parameter values, SI
  double fixed_rpm = 0.0;           // swept parameter: the speed of every hold, rpm
  // Cells [value index * swept + swept index], ascending along the swept axis in both directions.
  std::vector<MotionCell> up, down;
  bool SweptIsSpeed() const { return swept == "speed"; }
  const MotionCell& Up(size_t value, size_t row) const { return up[value * swept_values.size() + row]; }
  const MotionCell& Down(size_t value, size_t row) const { return down[value * swept_values.size() + row]; }
};

// The grid's stepped axis (speeds, rpm, or the swept parameter's values, SI) and parameter
// values as MotionMapOptions defines them.
std::vector<double> MapSweptValues(const MotionMapOptions& options);
std::vector<double> MapValues(const MotionMapOptions& options);

// Computes the map. False (why says it) only for invalid options or model; a simulation that
// fails in a cell makes that cell kFailed with its message, and the rest of that direction
// kFailed "not run" (its start state is gone); the down sweep then starts from rest at the top.
bool ComputeMotionMap(const Model& model, const MotionMapOptions& options, MotionMap* map,
                      std::string* why);

// The one-revolution-per-step Jacobians behind the classification, exposed for tests and tools.
// Jacobian of the n-revolution keyphasor map at constant rpm from the phase's state (t = 0 at a
// mark), through every event (Jet<double,4>: implicit-function and saltation terms); the phase
// is advanced n revolutions (its mode and state carried, t back to 0).
SimulationStatus SectionMapJacobian(const Model& model, double rpm, int n, const IntegratorOptions& options,
                                    Phase* phase, Eigen::Matrix4d* jacobian);
// When a Lyapunov estimate may stop before its revolutions: after min_revs averaged ones, as
// soon as the running mean lies outside [below, above] (1/rev).
struct LyapunovEarlyStop {
  int min_revs = 0;  // 0: never stop early
  double below = 0.0, above = 0.0;
};

// Largest Lyapunov exponent, 1/rev: a tangent vector (velocities scaled by 1/omega) carried
// through revs revolutions, renormalized every revolution, the logs of the first transient_revs
// dropped. Advances the phase by the revolutions run.
SimulationStatus LargestLyapunovPerRev(const Model& model, double rpm, int revs, int transient_revs,
                                       const IntegratorOptions& options, Phase* phase, double* lle,
                                       const LyapunovEarlyStop& stop = {});

}  // namespace rubid
