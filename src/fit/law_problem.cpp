#include "law_problem.h"

#include <cmath>
#include <limits>

#include "parallel_for.h"

namespace rubid::internal {

std::vector<double> LawProblem::ToInternal(const std::vector<double>& si) const {
  std::vector<double> u(si.size());
  for (size_t i = 0; i < si.size(); ++i) u[i] = free[i].ToInternal(si[i]);
  return u;
}

std::string LawProblem::LawName() const { return std::string(rubid::LawName(law)); }

namespace {

// One target's weighted residuals at x, counted and timed among the residual evaluations; a
// failing simulation is recorded in the counters.
bool EvaluateTarget(LawProblem& lp, const SweepTarget& t, const std::vector<double>& x,
                    std::vector<double>* r) {
  const Clock::time_point t0 = Clock::now();
  std::string why;
  const bool ok = EvaluateSweep(t, lp.free, x.data(), lp.config->forward, r, nullptr, &why);
  ++lp.counters.residual_evaluations;
  lp.counters.residual_ns +=
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
  if (!ok) lp.counters.Fail(why);
  return ok;
}

}  // namespace

double ScreenCost(LawProblem& lp, const std::vector<double>& x) {
  double cost = 0.0;
  for (const SweepTarget& t : lp.targets) {
    std::vector<double> r;
    if (!EvaluateTarget(lp, t, x, &r)) return std::numeric_limits<double>::infinity();
    cost += BinLossCost(t.loss, t.loss_scale, r.data(), r.size(), t.features.size());
  }
  return std::isfinite(cost) ? cost : std::numeric_limits<double>::infinity();
}

void AddSweepResiduals(LawProblem& lp, std::vector<double>& x, StartLog* log, bool bounds,
                       ceres::Problem* problem) {
  for (const SweepTarget& t : lp.targets) {
    problem->AddResidualBlock(NewSweepCost(&t, &lp.free, lp.config->forward,
                                           lp.config->derivatives, &lp.counters, log),
                              nullptr, x.data());  // the loss acts per bin, inside
  }
  if (!bounds) return;
  for (size_t i = 0; i < lp.free.size(); ++i) {
    if (lp.free[i].periodic) continue;
    problem->SetParameterLowerBound(x.data(), static_cast<int>(i), lp.lower_u[i]);
    problem->SetParameterUpperBound(x.data(), static_cast<int>(i), lp.upper_u[i]);
  }
}

StartOutcome RunStart(LawProblem& lp, int index, std::vector<double> x, int ceres_threads,
                      int max_iterations) {
  const Clock::time_point t0 = Clock::now();
  StartOutcome out;
  out.index = index;
  for (size_t i = 0; i < x.size(); ++i) out.initial.push_back(lp.free[i].FromInternal(x[i]));
  StartLog log;
  ceres::Problem problem;
  AddSweepResiduals(lp, x, &log, true, &problem);
  const ceres::Solver::Options opt =
      LevenbergMarquardtOptions(lp.config->solver, max_iterations, ceres_threads);
  ceres::Solver::Summary summary;
  ceres::Solve(opt, &problem, &summary);
  out.initial_cost = summary.initial_cost;
  out.cost = summary.final_cost;
  out.iterations = summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.failed = !summary.IsSolutionUsable() || !(summary.final_cost >= 0);
  out.termination = summary.message + " (" + std::to_string(summary.num_residual_evaluations) +
                    " residual, " + std::to_string(summary.num_jacobian_evaluations) +
                    " Jacobian evaluations)";
  out.failed_evaluations = log.failures;
  out.message = log.last_failure;
  for (size_t i = 0; i < x.size(); ++i) out.final.push_back(lp.free[i].FromInternal(x[i]));
  out.time_s = Seconds(t0);
  return out;
}

bool Jacobian(LawProblem& lp, const std::vector<double>& x, Eigen::MatrixXd* J,
              std::vector<int>* dropped, std::string* why) {
  const int p = static_cast<int>(lp.free.size());
  int rows = 0;
  for (const SweepTarget& t : lp.targets) rows += t.num_residuals();
  *J = Eigen::MatrixXd::Zero(rows, p);
  const int ns = static_cast<int>(lp.targets.size());
  dropped->assign(ns, 0);
  std::vector<std::vector<double>> jac(ns);
  std::vector<std::string> whys(ns);
  std::vector<char> ok(ns, 0);
  // The sweeps are independent: in parallel (nothing else runs at this point of the fit).
  ParallelFor(ns, lp.config->threads, [&](int s) {
    std::vector<double> r;
    ok[s] = EvaluateSweepJacobian(lp.targets[s], lp.free, x.data(), lp.config->forward,
                                  lp.config->derivatives, &r, &jac[s], &(*dropped)[s], &whys[s]);
  });
  int row = 0;
  for (int s = 0; s < ns; ++s) {
    if (!ok[s]) {
      *why = whys[s];
      return false;
    }
    const SweepTarget& t = lp.targets[s];
    for (int k = 0; k < t.num_residuals(); ++k) {
      for (int i = 0; i < p; ++i) (*J)(row + k, i) = jac[s][static_cast<size_t>(k) * p + i];
    }
    row += t.num_residuals();
  }
  return true;
}

bool Replays(const LawProblem& lp, const std::vector<double>& x, std::string* why) {
  for (const SweepTarget& t : lp.targets) {
    std::vector<double> r;
    if (!EvaluateSweep(t, lp.free, x.data(), lp.config->forward, &r, nullptr, why)) return false;
  }
  return true;
}

void UpdateNuisanceAt(LawProblem& lp, const std::vector<double>& x, bool spread) {
  const FitConfig& c = *lp.config;
  if (!c.noise_bias && !(spread && c.replay_spread_draws > 0)) return;
  std::vector<SweepTarget*> all;
  for (SweepTarget& t : lp.targets) all.push_back(&t);
  for (SweepTarget& t : lp.held) all.push_back(&t);
  // Each sweep's bias is its own (fixed-seed draws per sweep): the sweeps run in parallel.
  ParallelFor(static_cast<int>(all.size()), c.threads,
              [&](int i) { UpdateNuisance(c, lp.free, x.data(), all[i], spread); });
}

double GaussianNegTwoLogLikelihood(LawProblem& lp, const std::vector<double>& x) {
  double v = 0.0;
  for (const SweepTarget& t : lp.targets) {
    std::vector<double> r;
    if (!EvaluateTarget(lp, t, x, &r)) return std::numeric_limits<double>::infinity();
    for (double ri : r) v += ri * ri;
    for (double s : t.sigma) v += 2.0 * std::log(s);
  }
  return std::isfinite(v) ? v : std::numeric_limits<double>::infinity();
}

double NegLogLikelihood(const LawProblem& lp, double cost) {
  double v = cost;
  for (const SweepTarget& t : lp.targets) {
    for (double s : t.sigma) v += std::log(s);
  }
  return v;
}

}  // namespace rubid::internal
