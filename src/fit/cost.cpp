#include "fit/cost.h"

#include <ceres/dynamic_numeric_diff_cost_function.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <optional>
#include <random>

namespace rubid {

void EvaluationCounters::Fail(const std::string& message) {
  ++failures;
  std::lock_guard<std::mutex> lock(mutex);
  last_failure = message;
}

ceres::Solver::Options LevenbergMarquardtOptions(const SolverSettings& s, int max_iterations,
                                                 int threads) {
  ceres::Solver::Options opt;
  opt.minimizer_type = ceres::TRUST_REGION;
  opt.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  opt.linear_solver_type = ceres::DENSE_QR;
  opt.max_num_iterations = max_iterations;
  opt.function_tolerance = s.function_tolerance;
  opt.gradient_tolerance = s.gradient_tolerance;
  opt.parameter_tolerance = s.parameter_tolerance;
  opt.initial_trust_region_radius = s.initial_trust_region_radius;
  opt.num_threads = threads;
  // Ceres handles bounds by projecting the step; its extra line search would cost two
  // Jacobians (full simulations with derivatives) per iteration.
  if (!s.bounds_line_search) opt.max_num_line_search_step_size_iterations = 0;
  opt.logging_type = ceres::SILENT;
  opt.minimizer_progress_to_stdout = false;
  return opt;
}

int JetSizeFor(int n) {
  // The defaults' own sizes exactly (rebound 4, piecewise 5 free parameters); SSE2 packs two
  // derivatives, so the odd size buys little (Fit/eval/jacobian/jet:5 against jet:6, bench_fit).
  for (int size : {2, 4, 5, 6, 8, 12}) {
    if (n <= size) return size;
  }
  return -1;
}

bool EvaluateSweep(const SweepTarget& target, const std::vector<FreeParameter>& free,
                   const double* x, const ForwardOptions& forward, std::vector<double>* residuals,
                   ForwardResult* result, std::string* why) {
  ForwardResult fr;
  if (!ReplayResiduals(target, ModelAt(target, free, x), forward, &fr, residuals, why)) return false;
  if (result) *result = std::move(fr);
  return true;
}

namespace {

bool JetDispatch(const SweepTarget& t, const std::vector<FreeParameter>& free, const double* x,
                 const ForwardOptions& forward, double* r, double* J, int* dropped,
                 std::string* why) {
  switch (JetSizeFor(static_cast<int>(free.size()))) {
    case 2: return EvaluateSweepJets<2>(t, free, x, forward, r, J, dropped, why);
    case 4: return EvaluateSweepJets<4>(t, free, x, forward, r, J, dropped, why);
    case 5: return EvaluateSweepJets<5>(t, free, x, forward, r, J, dropped, why);
    case 6: return EvaluateSweepJets<6>(t, free, x, forward, r, J, dropped, why);
    case 8: return EvaluateSweepJets<8>(t, free, x, forward, r, J, dropped, why);
    case 12: return EvaluateSweepJets<12>(t, free, x, forward, r, J, dropped, why);
  }
  *why = "more than " + std::to_string(kMaxFreeParameters) + " free parameters";
  return false;
}

using Clock = std::chrono::steady_clock;
long long Ns(Clock::time_point t0) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
}

class SweepCost final : public ceres::CostFunction {
 public:
  SweepCost(const SweepTarget* target, const std::vector<FreeParameter>* free,
            const ForwardOptions& forward, EvaluationCounters* counters, StartLog* log)
      : target_(target), free_(free), forward_(forward), counters_(counters), log_(log) {
    // The loss's curvature rows (bin_loss.h) follow the target's residuals.
    extra_ = BinLossExtraRows(target->loss, target->num_residuals(), target->features.size());
    set_num_residuals(target->num_residuals() + static_cast<int>(extra_));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(free->size()));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Clock::time_point t0 = Clock::now();
    std::string why;
    bool ok;
    if (jacobians && jacobians[0]) {
      ok = Jets(parameters[0], residuals, jacobians[0], &why);
      ++counters_->jacobian_evaluations;
      counters_->jacobian_ns += Ns(t0);
    } else {
      std::vector<double> r;
      ok = EvaluateSweep(*target_, *free_, parameters[0], forward_, &r, nullptr, &why);
      if (ok) std::copy(r.begin(), r.end(), residuals);
      ++counters_->residual_evaluations;
      counters_->residual_ns += Ns(t0);
    }
    if (ok) {
      const size_t m = target_->num_residuals(), p = parameter_block_sizes()[0];
      double* J = jacobians ? jacobians[0] : nullptr;
      ApplyBinLoss(target_->loss, target_->loss_scale, residuals, J, m,
                   target_->features.size(), p, extra_ ? residuals + m : nullptr,
                   extra_ && J ? J + m * p : nullptr);
      if (extra_ && !J) std::fill(residuals + m, residuals + m + extra_, 0.0);
    } else {
      counters_->Fail(why);
      if (log_) {
        log_->last_failure = why;
        ++log_->failures;
      }
    }
    return ok;
  }

 private:
  bool Jets(const double* x, double* r, double* J, std::string* why) const {
    int dropped = 0;
    const bool ok = JetDispatch(*target_, *free_, x, forward_, r, J, &dropped, why);
    counters_->dropped_bins += dropped;
    return ok;
  }

  const SweepTarget* target_;
  const std::vector<FreeParameter>* free_;
  ForwardOptions forward_;
  EvaluationCounters* counters_;
  StartLog* log_;
  size_t extra_ = 0;
};

// Residuals only, for ceres::DynamicNumericDiffCostFunction (central differences).
struct ResidualFunctor {
  const SweepTarget* target;
  const std::vector<FreeParameter>* free;
  ForwardOptions forward;
  EvaluationCounters* counters;
  StartLog* log;
  bool operator()(double const* const* parameters, double* residuals) const {
    const Clock::time_point t0 = Clock::now();
    std::vector<double> r;
    std::string why;
    const bool ok = EvaluateSweep(*target, *free, parameters[0], forward, &r, nullptr, &why);
    if (ok) {
      std::copy(r.begin(), r.end(), residuals);
      ApplyBinLoss(target->loss, target->loss_scale, residuals, nullptr, r.size(),
                   target->features.size(), 0);
    }
    ++counters->residual_evaluations;
    counters->residual_ns += Ns(t0);
    if (!ok) {
      counters->Fail(why);
      if (log) {
        log->last_failure = why;
        ++log->failures;
      }
    }
    return ok;
  }
};

// Steps of 1e-4 in the fitting coordinates (relative for log-scaled parameters): far above the
// integration noise (rtol 1e-7), far below the scale on which the response curves.
ceres::NumericDiffOptions NumericOptions() {
  ceres::NumericDiffOptions o;
  o.relative_step_size = 1e-4;
  return o;
}

// Ceres' central differences, with the irregular bins' rows zeroed as in the Jet path.
class NumericSweepCost final : public ceres::CostFunction {
 public:
  NumericSweepCost(const SweepTarget* target, const std::vector<FreeParameter>* free,
                   const ForwardOptions& forward, EvaluationCounters* counters, StartLog* log)
      : target_(target),
        inner_(new ResidualFunctor{target, free, forward, counters, log}, ceres::TAKE_OWNERSHIP,
               NumericOptions()) {
    inner_.AddParameterBlock(static_cast<int>(free->size()));
    inner_.SetNumResiduals(target->num_residuals());
    set_num_residuals(target->num_residuals());
    mutable_parameter_block_sizes()->push_back(static_cast<int>(free->size()));
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (!inner_.Evaluate(parameters, residuals, jacobians)) return false;
    if (jacobians && jacobians[0]) {
      const size_t nf = target_->features.size(), p = parameter_block_sizes()[0];
      for (size_t k = 0; k < static_cast<size_t>(num_residuals()); ++k) {
        if (target_->irregular[k / nf]) {
          std::fill(jacobians[0] + k * p, jacobians[0] + (k + 1) * p, 0.0);
        }
      }
    }
    return true;
  }

 private:
  const SweepTarget* target_;
  ceres::DynamicNumericDiffCostFunction<ResidualFunctor, ceres::CENTRAL> inner_;
};

}  // namespace

bool ComputeNoiseBias(SweepTarget* target, const std::vector<FreeParameter>& free,
                      const double* x, const ForwardOptions& forward, int draws, std::string* why) {
  std::fill(target->bias.begin(), target->bias.end(), 0.0);
  const FitSweep& sweep = *target->sweep;
  if (!(sweep.noise_m > 0) || draws < 1) return true;
  ForwardOptions all = forward;
  all.orbit_revs = 1 << 30;  // keep every sample of every bin
  ForwardResult fr;
  std::vector<double> r;
  if (!EvaluateSweep(*target, free, x, all, &r, &fr, why)) return false;
  const size_t nf = target->features.size();
  std::mt19937 rng(20261213u);
  std::normal_distribution<double> noise(0.0, sweep.noise_m);
  try {
    for (size_t b = 0; b < fr.orbits.size(); ++b) {
      const SynchronousRecord& clean = fr.orbits[b];
      std::vector<double> sum(nf, 0.0);
      for (int k = 0; k < draws; ++k) {
        SynchronousRecord noisy = clean;
        for (double& v : noisy.x) v += noise(rng);
        for (double& v : noisy.y) v += noise(rng);
        const Features f = ExtractFeatures(noisy, forward.features);
        for (size_t i = 0; i < nf; ++i) sum[i] += FeatureValue(f, target->features[i]);
      }
      for (size_t i = 0; i < nf; ++i) {
        const FeatureId id = target->features[i];
        if (IsPhase(id)) continue;  // unbiased
        target->bias[b * nf + i] = sum[i] / draws - FeatureValue(fr.features[b], id);
      }
    }
  } catch (const std::exception& e) {
    *why = "sweep '" + sweep.name + "': noise bias: " + e.what();
    return false;
  }
  return true;
}

bool ComputeReplaySpread(SweepTarget* target, const std::vector<FreeParameter>& free,
                         const double* x, const ForwardOptions& forward, int draws,
                         double perturbation, std::string* why) {
  const size_t m = target->num_residuals(), nf = target->features.size();
  std::vector<double> sigma_model(m, 0.0);
  if (draws < 1 || !(perturbation > 0)) return target->SetModelError(sigma_model), true;
  const Model model = ModelAt(*target, free, x);
  ForwardResult fr;
  std::vector<double> r0, r;
  if (!ReplayResiduals(*target, model, forward, &fr, &r0, why)) return false;
  std::mt19937 rng(20261217u);
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<double> sum2(m, 0.0);
  // Shooting nodes are data with errors: each draw also moves every node by its standard errors
  // (on calibration task 10 the errors are 1.1-1.4 of them at the median), so that a bin
  // restarted there carries the free transient its node's error starts (~3 um from 0.5 mm/s)
  // in its model-error sigma instead of in K_c's interval.
  const bool shoots = Shoots(forward, *target->sweep);
  FitSweep moved;
  SweepTarget moved_target;
  if (shoots) {
    moved = *target->sweep;
    moved_target = *target;
    moved_target.sweep = &moved;
  }
  for (int k = 0; k < draws; ++k) {
    // Far below what a rig measures: only bins whose replay amplifies it (chaotic motion,
    // coexisting branches) move.
    Model perturbed = model;
    perturbed.e *= 1.0 + perturbation * z(rng);
    perturbed.beta += perturbation * z(rng);
    if (shoots) {
      for (size_t b = 0; b < moved.shooting.size(); ++b) {
        const std::optional<InitialState>& from = target->sweep->shooting[b].state;
        if (!from) continue;
        InitialState& s = *moved.shooting[b].state;
        s.x_m = from->x_m + from->sigma_position_m * z(rng);
        s.y_m = from->y_m + from->sigma_position_m * z(rng);
        s.vx_m_per_s = from->vx_m_per_s + from->sigma_velocity_m_per_s * z(rng);
        s.vy_m_per_s = from->vy_m_per_s + from->sigma_velocity_m_per_s * z(rng);
      }
    }
    if (!ReplayResiduals(shoots ? moved_target : *target, perturbed, forward, &fr, &r, why)) {
      return false;
    }
    for (size_t i = 0; i < m; ++i) {
      double d = (r[i] - r0[i]) / target->scale[i];
      if (IsPhase(target->features[i % nf])) d = std::remainder(d, 360.0);
      sum2[i] += d * d;
    }
  }
  // Two independent draws of a chaotic feature differ by sqrt(2) of its spread.
  for (size_t i = 0; i < m; ++i) sigma_model[i] = std::sqrt(sum2[i] / (2.0 * draws));
  target->SetModelError(sigma_model);
  return true;
}

void UpdateNuisance(const FitConfig& config, const std::vector<FreeParameter>& free,
                    const double* x, SweepTarget* target, bool spread) {
  std::string why;
  SweepTarget trial = *target;
  if (config.noise_bias &&
      ComputeNoiseBias(&trial, free, x, config.forward, config.noise_bias_draws, &why)) {
    target->bias = trial.bias;
  }
  trial = *target;
  if (spread && config.replay_spread_draws > 0 &&
      ComputeReplaySpread(&trial, free, x, config.forward, config.replay_spread_draws,
                          config.replay_spread_perturbation, &why)) {
    *target = std::move(trial);
  }
}

bool EvaluateSweepJacobian(const SweepTarget& target, const std::vector<FreeParameter>& free,
                           const double* x, const ForwardOptions& forward, Derivatives derivatives,
                           std::vector<double>* residuals, std::vector<double>* jacobian,
                           int* dropped_bins, std::string* why) {
  const int m = target.num_residuals(), p = static_cast<int>(free.size());
  residuals->assign(m, 0.0);
  jacobian->assign(static_cast<size_t>(m) * p, 0.0);
  if (dropped_bins) *dropped_bins = 0;
  if (derivatives == Derivatives::kAutomatic) {
    return JetDispatch(target, free, x, forward, residuals->data(), jacobian->data(),
                       dropped_bins, why);
  }
  EvaluationCounters counters;
  StartLog log;
  std::unique_ptr<ceres::CostFunction> cost(
      NewSweepCost(&target, &free, forward, derivatives, &counters, &log));
  const double* params[] = {x};
  double* jac[] = {jacobian->data()};
  if (!cost->Evaluate(params, residuals->data(), jac)) {
    *why = log.last_failure;
    return false;
  }
  return true;
}

ceres::CostFunction* NewSweepCost(const SweepTarget* target, const std::vector<FreeParameter>* free,
                                  const ForwardOptions& forward, Derivatives derivatives,
                                  EvaluationCounters* counters, StartLog* log) {
  if (derivatives == Derivatives::kAutomatic) {
    return new SweepCost(target, free, forward, counters, log);
  }
  return new NumericSweepCost(target, free, forward, counters, log);
}

}  // namespace rubid
