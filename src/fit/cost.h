// The Ceres residual block of one sweep: the replayed sweep's features against the measured ones.
// Jacobians come from ceres::Jet through the simulator (exact, event times included), with the
// Jet size chosen at run time from the number of free parameters (2, 4, 5, 6, 8 or 12); numeric
// central differences (ceres::DynamicNumericDiffCostFunction) are the documented fallback.
// A simulation that fails makes Evaluate return false: Ceres counts a failed evaluation and
// shrinks its step; it never throws out of Evaluate.
#pragma once

#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <string>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/solver.h>

#include "rubid/fit/config.h"
#include "rubid/fit/forward.h"
#include "rubid/fit/problem.h"

namespace rubid {

// Shared by the cost functions of a fit (thread-safe): how much work, where the time went.
struct EvaluationCounters {
  std::atomic<long> residual_evaluations{0};  // simulations without derivatives
  std::atomic<long> jacobian_evaluations{0};  // simulations with derivatives
  std::atomic<long> failures{0};
  std::atomic<long> dropped_bins{0};          // bins whose derivatives were dropped (chaos)
  std::atomic<long long> residual_ns{0}, jacobian_ns{0};
  std::mutex mutex;
  std::string last_failure;  // the latest failure's message
  void Fail(const std::string& message);
};

// Per start: the latest failure message of its own evaluations (not shared between threads).
struct StartLog {
  std::string last_failure;
  long failures = 0;
};

// Largest number of free parameters the automatic derivatives handle.
constexpr int kMaxFreeParameters = 12;
// The Jet size used for n free parameters (the smallest of 2, 4, 5, 6, 8, 12 that holds them).
int JetSizeFor(int n_free);

// A new cost function (caller owns it). target, free, counters, log must outlive it.
ceres::CostFunction* NewSweepCost(const SweepTarget* target, const std::vector<FreeParameter>* free,
                                  const ForwardOptions& forward, Derivatives derivatives,
                                  EvaluationCounters* counters, StartLog* log);

// The Levenberg-Marquardt settings of every solve in a fit (starts, polish, profile refits).
ceres::Solver::Options LevenbergMarquardtOptions(const SolverSettings& settings,
                                                 int max_iterations, int threads);

// The model of the target's sweep at internal parameters x.
template <typename T>
ModelT<T> ModelAt(const SweepTarget& target, const std::vector<FreeParameter>& free, const T* x) {
  ModelT<T> model = CastModel<T>(target.base, [](double v) { return T(v); });
  for (size_t i = 0; i < free.size(); ++i) *FindParameter(model, free[i].name) = free[i].FromInternalT(x[i]);
  return model;
}

// The target's sweep replayed with the model and its residuals, for either scalar: a failed or
// throwing simulation, or a non-finite residual, is a failure naming the sweep (never a throw).
template <typename T>
bool ReplayResiduals(const SweepTarget& target, const ModelT<T>& model,
                     const ForwardOptions& forward, ForwardResultT<T>* fr, std::vector<T>* r,
                     std::string* why) {
  SimulationStatus st;
  try {
    st = SimulateSweep(model, *target.sweep, forward, fr);
  } catch (const std::exception& e) {
    st = {false, std::string("sweep '") + target.sweep->name + "': " + e.what()};
  }
  if (!st.ok) {
    *why = st.message;
    return false;
  }
  r->assign(target.num_residuals(), T(0.0));
  SweepResiduals(target, fr->features, r->data());
  for (size_t k = 0; k < r->size(); ++k) {
    if (!std::isfinite(ValueOf((*r)[k]))) {
      *why = "sweep '" + target.sweep->name + "': non-finite residual " + std::to_string(k);
      return false;
    }
  }
  return true;
}

// Residuals (and optionally the whole forward result: features, orbits) at internal x, in double.
bool EvaluateSweep(const SweepTarget& target, const std::vector<FreeParameter>& free,
                   const double* x, const ForwardOptions& forward, std::vector<double>* residuals,
                   ForwardResult* result, std::string* why);

// Sets target->bias: the mean change of each (non-phase) feature when Gaussian probe noise of the
// sweep's noise_m is added to the model's samples at x, over `draws` fixed-seed draws (the
// same draws every call, so the result is deterministic). No-op when noise_m is 0.
bool ComputeNoiseBias(SweepTarget* target, const std::vector<FreeParameter>& free,
                      const double* x, const ForwardOptions& forward, int draws, std::string* why);

// Sets target->sigma_model (and with it sigma and scale): per residual, the spread of the model's
// feature over `draws` replays at x with e and beta perturbed by `perturbation` (relative, rad;
// fixed-seed draws, so deterministic). Regular bins move by ~perturbation and keep their sigma;
// a bin whose replay amplifies rounding (chaotic motion, a branch about to jump) gets a
// model-error sigma of its own size, so that it cannot rule the cost by chance (docs/fit-config.md).
// Where the sweep shoots, each draw also moves every node by its standard errors.
bool ComputeReplaySpread(SweepTarget* target, const std::vector<FreeParameter>& free,
                         const double* x, const ForwardOptions& forward, int draws,
                         double perturbation, std::string* why);

// The nuisance terms at x that a descent holds fixed: the noise bias (config.noise_bias) and
// the replay spread (config.replay_spread_draws > 0, and spread). A term that cannot be
// computed (a replay fails at x) keeps its previous value.
void UpdateNuisance(const FitConfig& config, const std::vector<FreeParameter>& free,
                    const double* x, SweepTarget* target, bool spread = true);

// Residuals and the row-major Jacobian (residuals x free) by the chosen derivatives (Jets of
// the size JetSizeFor picks, or Ceres' central differences); dropped_bins as below.
bool EvaluateSweepJacobian(const SweepTarget& target, const std::vector<FreeParameter>& free,
                           const double* x, const ForwardOptions& forward, Derivatives derivatives,
                           std::vector<double>* residuals, std::vector<double>* jacobian,
                           int* dropped_bins, std::string* why);

// Residuals and the row-major Jacobian (residuals x free) with Jets of size N; dropped_bins
// (optional) counts the bins whose derivatives the chaos guard dropped.
template <int N>
bool EvaluateSweepJets(const SweepTarget& target, const std::vector<FreeParameter>& free,
                       const double* x, const ForwardOptions& forward, double* residuals,
                       double* jacobian, int* dropped_bins, std::string* why);

}  // namespace rubid
