// Baseline integrators of the same model (rotor.h), for the benchmarks to compare rubid against:
// the paper's kind of fixed-step RK4, GSL's rk8pd with bracketed event location, SUNDIALS CVODE
// with its root-finding. Each runs the holds of a stepped sweep and samples them the way rubid
// does (S samples a revolution at theta = 2 pi (n + j / S)), so that pk-pk comes from rubid's
// ExtractFeatures for all alike.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "rubid/features/features.h"
#include "rubid/model/model.h"

namespace rubid::bench {

struct HoldStats {
  long steps = 0;      // accepted steps
  long rejected = 0;   // rejected steps (adaptive methods)
  long rhs = 0;        // right-hand-side evaluations, event location included
  long events = 0;     // located switches (restarts for CVODE)
};

struct HoldStatus {
  bool ok = true;
  std::string message;  // on failure: which baseline, at what speed and time
};

// Error control of the adaptive baselines, in rubid's terms (IntegratorOptions).
struct Tolerances {
  double rtol = 1e-9;
  double atol_position = 1e-15;  // m
  double atol_velocity = 1e-13;  // m/s
  double event_time = 1e-10;     // event location: bracket width, in revolutions
  double max_step_revs = 1.0 / 16;  // longest step, revolutions (as rubid: one extremum a step)
};

class Baseline {
 public:
  virtual ~Baseline() = default;
  virtual std::string name() const = 0;
  // One hold at constant speed from a keyphasor mark (t = 0): `settle` revolutions unsampled,
  // then `measure` revolutions sampled `spr` times each into *record (replaced). u = (x, y, x', y')
  // in m and m/s carries the state in and out.
  virtual HoldStatus Hold(const Model& model, double rpm, int settle, int measure, int spr,
                          double u[4], SynchronousRecord* record, HoldStats* stats) = 0;
};

// Classical RK4 at a fixed number of steps a revolution; the force is re-evaluated by sign tests
// at every stage (no event location), as in the paper. Samples by cubic Hermite between steps.
std::unique_ptr<Baseline> MakeRk4(int steps_per_rev = 2000);

// GSL gsl_odeiv2 rk8pd, adaptive (scaled control with rubid's per-component atol), the side of
// every switching surface held over a step; a step that crosses one is cut back to the crossing,
// found by a GSL bracketing solver on the step fraction (bisection, or Brent). Samples by quintic
// Hermite inside each step.
enum class RootMethod { kBisection, kBrent };
std::unique_ptr<Baseline> MakeGslRk8pd(const Tolerances& tol, RootMethod root = RootMethod::kBrent);

// SUNDIALS CVODE 6 with CVodeRootInit on the switching surfaces and CVodeReInit at each root;
// samples by CVODE's own interpolation (CV_NORMAL output times).
enum class CvodeMethod {
  kAdamsFixedPoint,  // Adams-Moulton with fixed-point iteration (non-stiff)
  kAdamsNewton,      // Adams-Moulton with Newton and a dense 4x4 Jacobian
  kBdfNewton,        // BDF with Newton and the analytic dense Jacobian
};
std::unique_ptr<Baseline> MakeCvode(const Tolerances& tol, CvodeMethod method);

// A stepped sweep with a baseline: one hold per speed, the state carried from speed to speed,
// features by rubid's ExtractFeatures. Stops at the first failing hold.
HoldStatus BaselineSweep(Baseline& baseline, const Model& model,
                         const std::vector<double>& speeds_rpm, int settle, int measure, int spr,
                         const FeatureOptions& features, double u[4], std::vector<Features>* out,
                         HoldStats* stats);

}  // namespace rubid::bench
