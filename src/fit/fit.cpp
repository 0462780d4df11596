#include "rubid/fit/fit.h"

#include <ceres/ceres.h>
#include <gsl/gsl_qrng.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>

#include "parallel_for.h"
#include "rubid/fit/cost.h"
#include "rubid/util/units.h"

namespace rubid {

std::vector<std::vector<double>> SobolPoints(int dim, int n) {
  std::vector<std::vector<double>> out;
  if (dim < 1 || n < 1) return out;
  gsl_qrng* q = gsl_qrng_alloc(gsl_qrng_sobol, static_cast<unsigned>(dim));
  std::vector<double> p(dim);
  while (static_cast<int>(out.size()) < n) {
    gsl_qrng_get(q, p.data());
    bool origin = true;
    for (double v : p) origin = origin && v == 0.0;
    if (!origin) out.push_back(p);
  }
  gsl_qrng_free(q);
  return out;
}

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string Fmt(double v, int precision = 4) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

// Everything one law's starts share (read-only during the solves).
struct LawProblem {
  const FitConfig* config = nullptr;
  std::vector<FreeParameter> free;
  std::vector<SweepTarget> targets;  // fitted sweeps
  std::vector<double> lower_u, upper_u;  // internal bounds
  EvaluationCounters counters;
};

// Ceres' cost 0.5 sum over bins of rho(|r_bin|^2) at x, from residuals alone (no
// derivatives: a sixth of a Jacobian's price); +inf where a simulation fails, so that such a
// point ranks last. Its simulations count among the residual evaluations.
double ScreenCost(LawProblem& lp, const std::vector<double>& x) {
  double cost = 0.0;
  for (const SweepTarget& t : lp.targets) {
    const Clock::time_point t0 = Clock::now();
    std::vector<double> r;
    std::string why;
    const bool ok = EvaluateSweep(t, lp.free, x.data(), lp.config->forward, &r, nullptr, &why);
    ++lp.counters.residual_evaluations;
    lp.counters.residual_ns +=
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
    if (!ok) {
      lp.counters.Fail(why);
      return std::numeric_limits<double>::infinity();
    }
    cost += BinLossCost(t.loss, t.loss_scale, r.data(), r.size(), t.features.size());
  }
  return std::isfinite(cost) ? cost : std::numeric_limits<double>::infinity();
}

// Builds the Ceres problem over x (one residual block per sweep, one shared parameter block).
void BuildProblem(LawProblem& lp, std::vector<double>& x, StartLog* log, ceres::Problem* problem) {
  for (const SweepTarget& t : lp.targets) {
    problem->AddResidualBlock(NewSweepCost(&t, &lp.free, lp.config->forward,
                                           lp.config->derivatives, &lp.counters, log),
                              nullptr, x.data());  // the loss acts per bin, inside
  }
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
  BuildProblem(lp, x, &log, &problem);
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

// Dense weighted Jacobian at x (residuals x free, sweeps stacked), loss not applied; the bins
// whose derivatives the chaos guard dropped, per sweep.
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

bool HasFeature(const FitConfig& c, const char* prefix) {
  for (const FeatureSetting& f : c.features) {
    if (f.name.rfind(prefix, 0) == 0) return true;
  }
  return false;
}

bool OnlyPkPk(const FitConfig& c) {
  for (const FeatureSetting& f : c.features) {
    if (f.name != "pp_x" && f.name != "pp_y") return false;
  }
  return true;
}

// What the user can do about a parameter the features cannot determine.
std::string Advice(const FitConfig& c, const std::string& name) {
  if (name == "nu" && OnlyPkPk(c)) {
    return "; pk-pk alone cannot pin down the restitution (the paper found nu barely changes "
           "pk-pk): add orbit features (mean_y, amp_2x_y, amp_half_y, phase_1x_y) or fix nu";
  }
  if (name == "beta" && !HasFeature(c, "phase")) {
    return "; pk-pk and amplitudes do not depend on the unbalance angle (it shifts the orbit in "
           "time): add phase_1x_x / phase_1x_y or fix beta";
  }
  return "";
}

// Covariance, correlation, singular values and the identifiability flags at the best start.
void Uncertainty(LawProblem& lp, const std::vector<double>& x, LawFit* fit) {
  const FitConfig& c = *lp.config;
  const UncertaintySettings& u = c.uncertainty;
  const int p = static_cast<int>(lp.free.size());
  std::vector<std::string> reasons(p);
  std::vector<double> s_u(p, -1.0);

  Eigen::MatrixXd J;
  std::string why;
  std::vector<int> dropped;
  if (!Jacobian(lp, x, &J, &dropped, &why)) {
    fit->covariance_message = "Jacobian at the best start failed: " + why;
    for (int i = 0; i < p; ++i) reasons[i] = "no uncertainty: " + fit->covariance_message;
  } else {
    for (size_t s = 0; s < dropped.size() && s < fit->sweeps.size(); ++s) {
      fit->sweeps[s].derivatives_dropped_bins = dropped[s];
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullV);
    const Eigen::VectorXd sv = svd.singularValues();
    for (int k = 0; k < sv.size(); ++k) fit->singular_values.push_back(sv[k]);
    const double smax = sv.size() > 0 ? sv[0] : 0.0;
    // Null space: directions the features do not see; name the parameters that make them up.
    for (int k = 0; k < p; ++k) {
      const double sk = k < sv.size() ? sv[k] : 0.0;
      if (smax > 0 && sk >= u.null_space_tolerance * smax) continue;
      const Eigen::VectorXd v = svd.matrixV().col(k);
      std::vector<int> members;
      for (int i = 0; i < p; ++i) {
        if (v[i] * v[i] > u.null_space_share) members.push_back(i);
      }
      for (int i : members) {
        std::string r = "in the null space of the Jacobian (singular value " +
                        Fmt(smax > 0 ? sk / smax : 0.0, 2) + " of the largest)";
        if (members.size() > 1) {
          r += ": only a combination with";
          for (int j : members) {
            if (j != i) r += " " + lp.free[j].name;
          }
          r += " is determined";
        } else {
          r += ": the features do not change with it";
        }
        if (reasons[i].empty()) reasons[i] = r + Advice(c, lp.free[i].name);
      }
    }
    // Covariance (J^T J)^+ by Ceres, dropping directions below the null-space tolerance.
    std::vector<double> xc = x;
    StartLog log;
    ceres::Problem problem;
    for (const SweepTarget& t : lp.targets) {
      problem.AddResidualBlock(NewSweepCost(&t, &lp.free, c.forward, c.derivatives, &lp.counters,
                                            &log),
                               nullptr, xc.data());
    }
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    co.min_reciprocal_condition_number = u.null_space_tolerance * u.null_space_tolerance;
    co.num_threads = c.threads;  // the Jacobian's sweeps (residual blocks) in parallel
    ceres::Covariance cov(co);
    std::vector<double> C(p * p, 0.0);
    const double* block = xc.data();
    if (cov.Compute(std::vector<const double*>{block}, &problem) &&
        cov.GetCovarianceBlock(block, block, C.data())) {
      fit->covariance_ok = true;
      const int dof = fit->n_residuals - p;
      const double chi2 = fit->rms * fit->rms * fit->n_residuals;
      fit->covariance_scale =
          u.scale_by_residual && dof > 0 ? std::max(1.0, chi2 / dof) : 1.0;
      fit->correlation.assign(p, std::vector<double>(p, 0.0));
      for (int i = 0; i < p; ++i) {
        s_u[i] = std::sqrt(std::max(0.0, C[i * p + i] * fit->covariance_scale));
        for (int j = 0; j < p; ++j) {
          const double d = std::sqrt(C[i * p + i] * C[j * p + j]);
          fit->correlation[i][j] = d > 0 ? C[i * p + j] / d : (i == j ? 1.0 : 0.0);
        }
      }
    } else {
      fit->covariance_message = "ceres::Covariance failed (" +
                                (log.last_failure.empty() ? std::string("rank-deficient Jacobian")
                                                          : log.last_failure) + ")";
      for (int i = 0; i < p; ++i) {
        if (reasons[i].empty()) reasons[i] = "no uncertainty: " + fit->covariance_message;
      }
    }
  }

  for (int i = 0; i < p; ++i) {
    const FreeParameter& f = lp.free[i];
    ParameterEstimate e;
    e.name = f.name;
    e.unit = std::string(ParameterUnit(f.name));
    e.free = true;
    e.log_scale = f.log;
    e.lower = f.lower;
    e.upper = f.upper;
    e.value = f.FromInternal(x[i]);
    if (f.periodic) e.value = std::remainder(e.value, 2 * kPi);  // into [-pi, pi]
    std::string& r = reasons[i];
    // On a bound: the optimum lies outside, the interval means nothing.
    if (r.empty() && !f.periodic) {
      const double span = lp.upper_u[i] - lp.lower_u[i];
      if (x[i] - lp.lower_u[i] <= u.bound_tolerance * span) {
        r = "at its lower bound " + Fmt(f.lower) + " " + e.unit + " (the data want it lower)";
      } else if (lp.upper_u[i] - x[i] <= u.bound_tolerance * span) {
        r = "at its upper bound " + Fmt(f.upper) + " " + e.unit + " (the data want it higher)";
      }
    }
    if (r.empty() && !(fit->rms <= u.max_rms)) {
      r = "the fit does not reach the noise (weighted rms " + Fmt(fit->rms, 3) + " > " +
          Fmt(u.max_rms, 3) + "): an interval about this minimum would hold nothing";
    }
    if (r.empty() && s_u[i] >= 0) {
      const double rel = f.log ? s_u[i]
                               : s_u[i] / std::max(std::abs(e.value), 0.1 * (f.upper - f.lower));
      if (!(rel <= u.max_relative_stderr)) {
        r = "relative standard error " + Fmt(100 * rel, 3) + " % exceeds " +
            Fmt(100 * u.max_relative_stderr, 3) + " %" + Advice(c, f.name);
      }
    }
    if (s_u[i] >= 0) {
      if (f.log) {
        e.std_error = (e.value + f.offset) * s_u[i];  // delta method
        e.ci_lower = std::exp(x[i] - 1.96 * s_u[i]) - f.offset;
        e.ci_upper = std::exp(x[i] + 1.96 * s_u[i]) - f.offset;
      } else {
        e.std_error = s_u[i];
        e.ci_lower = e.value - 1.96 * s_u[i];
        e.ci_upper = e.value + 1.96 * s_u[i];
      }
      // The bounds are physical (nu <= 1, db >= 0): no value past them is plausible, so the
      // interval stops there, and says so.
      if (!f.periodic && (e.ci_lower < f.lower || e.ci_upper > f.upper)) {
        e.ci_lower = std::max(e.ci_lower, f.lower);
        e.ci_upper = std::min(e.ci_upper, f.upper);
        e.ci_clipped = true;
      }
    }
    e.identifiable = r.empty() && s_u[i] >= 0;
    if (!e.identifiable) {
      e.reason = r.empty() ? "no standard error" : r;
      e.std_error = -1.0;  // say so rather than print a number
    }
    fit->parameters.push_back(e);
  }
}

// Profile-likelihood intervals of the parameters the config names, at the best start: each
// holds one free parameter on a path out from the estimate and refits the others
// (include/rubid/fit/profile.h). The first step is the Wald standard error where there is one.
void Profiles(LawProblem& lp, ContactLaw law, const std::vector<FitSweep>& fitted,
              const std::vector<double>& xb, const ProgressFn& progress, LawFit* fit) {
  const FitConfig& c = *lp.config;
  std::vector<double> estimate;
  for (size_t i = 0; i < lp.free.size(); ++i) estimate.push_back(lp.free[i].FromInternal(xb[i]));
  for (const std::string& name : c.uncertainty.profile) {
    int index = -1;
    for (size_t i = 0; i < lp.free.size(); ++i) {
      if (lp.free[i].name == name) index = static_cast<int>(i);
    }
    if (index < 0) continue;  // this law does not free it
    const FreeParameter& f = lp.free[index];
    ProfileOptions o;
    o.threshold = c.uncertainty.profile_threshold;
    o.max_steps = c.uncertainty.profile_max_steps;
    o.max_iterations = c.uncertainty.profile_max_iterations;
    o.refine = c.uncertainty.profile_refine;
    o.scan = c.uncertainty.profile_scan;
    o.scale = fit->covariance_scale;
    o.threads = c.threads;
    o.first_step = 0.05 * (lp.upper_u[index] - lp.lower_u[index]);
    for (const ParameterEstimate& e : fit->parameters) {
      if (e.name == name && e.std_error > 0) {
        o.first_step = f.log ? e.std_error / (e.value + f.offset) : e.std_error;
      }
    }
    ParameterProfile prof;
    std::string why;
    if (!ProfileParameter(c, law, fitted, estimate, name, o, &prof, &why)) {
      prof = ParameterProfile{};
      prof.name = name;
      prof.message = why;
    }
    if (progress) {
      progress("fit " + std::string(LawName(law)) + ": profile of " + name + ": " +
               (prof.ok ? std::to_string(prof.points.size()) + " points, 95 % [" +
                              (prof.lower_found ? Fmt(prof.lower) : std::string("-")) + ", " +
                              (prof.upper_found ? Fmt(prof.upper) : std::string("-")) + "] " +
                              std::string(ParameterUnit(name)) +
                              (prof.message.empty() ? "" : "; " + prof.message)
                        : "failed: " + prof.message) +
               " (" + Fmt(prof.wall_s, 3) + " s)");
    }
    // A rugged profile: the cost's steps along the parameter are as large as the threshold,
    // so neither interval holds what it says.
    for (ParameterEstimate& e : fit->parameters) {
      if (e.name == name && prof.rugged && e.identifiable) {
        e.identifiable = false;
        e.std_error = -1.0;  // as Uncertainty does for a parameter it cannot back
        e.reason = "its profile is rugged (steps in the cost as large as the 95 % threshold, from "
                   "bins that change regime with it): no interval can be trusted";
      }
    }
    fit->profiles.push_back(std::move(prof));
  }
}

// -log likelihood up to a constant: the cost plus the log of each residual's sigma, so that
// points whose replay spreads differ (model-error sigma, ComputeReplaySpread) compare fairly.
double NegLogLikelihood(const LawProblem& lp, double cost) {
  double v = cost;
  for (const SweepTarget& t : lp.targets) {
    for (double s : t.sigma) v += std::log(s);
  }
  return v;
}

// The profiles' lowest point, if one is below the fit's cost: the others refitted there, so a
// better start than the fit's. Returns its internal coordinates.
bool ProfileLowerPoint(const LawProblem& lp, const LawFit& fit, std::vector<double>* x) {
  const ProfilePoint* best = nullptr;
  for (const ParameterProfile& pr : fit.profiles) {
    if (!pr.lower_cost_found) continue;
    for (const ProfilePoint& pt : pr.points) {
      if (pt.others.size() == lp.free.size() && (!best || pt.cost < best->cost)) best = &pt;
    }
  }
  if (!best || !(best->cost < fit.cost)) return false;
  x->resize(lp.free.size());
  for (size_t i = 0; i < lp.free.size(); ++i) (*x)[i] = lp.free[i].ToInternal(best->others[i]);
  return true;
}

// A profile found a lower cost than the fit's: polish from there, with the nuisance terms (noise
// bias, replay spread) recomputed at that point, and keep the result when its -log likelihood is
// lower than the fit's; else the nuisance terms are put back. True when *xb moved.
bool RestartFromProfile(LawProblem& lp, std::vector<SweepTarget*> all_targets,
                        const std::function<void(const std::vector<double>&)>& update_nuisance,
                        const ProgressFn& progress, LawFit* fit, std::vector<double>* xb) {
  std::vector<double> x;
  if (!ProfileLowerPoint(lp, *fit, &x)) return false;
  const double before = NegLogLikelihood(lp, fit->cost);
  std::vector<SweepTarget> saved;
  for (const SweepTarget* t : all_targets) saved.push_back(*t);
  update_nuisance(x);
  StartOutcome o = RunStart(lp, -1, x, lp.config->threads, lp.config->solver.max_iterations);
  std::string why;
  std::vector<double> xo(x.size());
  for (size_t i = 0; i < x.size(); ++i) xo[i] = lp.free[i].ToInternal(o.final[i]);
  bool ok = !o.failed;
  for (const SweepTarget& t : lp.targets) {
    std::vector<double> r;
    ok = ok && EvaluateSweep(t, lp.free, xo.data(), lp.config->forward, &r, nullptr, &why);
  }
  const double after = ok ? NegLogLikelihood(lp, o.cost) : before;
  const bool better = ok && after < before;
  if (progress) {
    progress("fit " + std::string(LawName(fit->law)) + ": a profile found a lower cost; " +
             "polished from there: " + (ok ? "cost " + Fmt(o.cost, 6) : "failed") + ", " +
             (better ? "kept (-log likelihood " + Fmt(before, 6) + " -> " + Fmt(after, 6) + ")"
                     : "not kept"));
  }
  fit->profile_restarts.push_back(o);
  if (!better) {
    for (size_t i = 0; i < all_targets.size(); ++i) *all_targets[i] = std::move(saved[i]);
    return false;
  }
  fit->cost = o.cost;
  fit->converged = o.converged;
  *xb = xo;
  return true;
}

}  // namespace

const ParameterProfile* LawFit::FindProfile(const std::string& name) const {
  for (const ParameterProfile& p : profiles) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

bool FitLaw(const FitConfig& config, ContactLaw law, const std::vector<FitSweep>& fitted,
            const std::vector<FitSweep>& heldout, const ProgressFn& progress, LawFit* fit,
            std::string* error) {
  const Clock::time_point t0 = Clock::now();
  *fit = LawFit{};
  fit->law = law;
  const std::string lname(LawName(law));
  std::string why;
  if (!config.IsValid(&why)) {
    *error = why;
    return false;
  }
  LawProblem lp;
  lp.config = &config;
  if (!FreeParameters(config, law, fitted, &lp.free, &why)) {
    *error = lname + ": " + why;
    return false;
  }
  if (static_cast<int>(lp.free.size()) > kMaxFreeParameters) {
    *error = lname + ": more than " + std::to_string(kMaxFreeParameters) + " free parameters";
    return false;
  }
  lp.targets.resize(fitted.size());
  for (size_t s = 0; s < fitted.size(); ++s) {
    if (!fitted[s].IsValid(&why) || !MakeSweepTarget(config, law, fitted[s], &lp.targets[s], &why)) {
      *error = lname + ": sweep '" + fitted[s].name + "': " + why;
      return false;
    }
    fit->n_residuals += lp.targets[s].num_residuals();
  }
  std::vector<SweepTarget> held(heldout.size());
  for (size_t s = 0; s < heldout.size(); ++s) {
    if (!heldout[s].IsValid(&why) || !MakeSweepTarget(config, law, heldout[s], &held[s], &why)) {
      *error = lname + ": held-out sweep '" + heldout[s].name + "': " + why;
      return false;
    }
  }
  const int p = static_cast<int>(lp.free.size());
  fit->n_parameters = p;
  std::vector<double> x0(p);
  for (int i = 0; i < p; ++i) {
    const FreeParameter& f = lp.free[i];
    fit->free_names.push_back(f.name);
    lp.lower_u.push_back(f.ToInternal(f.lower));
    lp.upper_u.push_back(f.ToInternal(f.upper));
    x0[i] = f.ToInternal(f.start);
  }
  // Probe-noise bias of the measured features, from the model at the given start (refined at
  // the best start below). A start that cannot be simulated leaves it 0 until then.
  // Each sweep's bias is its own (fixed-seed draws per sweep): the sweeps run in parallel.
  std::vector<SweepTarget*> all_targets;
  for (SweepTarget& t : lp.targets) all_targets.push_back(&t);
  for (SweepTarget& t : held) all_targets.push_back(&t);
  // The replay's own spread (model-error sigma) only at the best start: the spread at a far start
  // would blank the bins that are chaotic there, not those chaotic at the optimum.
  auto update_bias = [&](const std::vector<double>& x, bool spread) {
    if (!config.noise_bias && !(spread && config.replay_spread_draws > 0)) return;
    ParallelFor(static_cast<int>(all_targets.size()), config.threads, [&](int i) {
      UpdateNuisance(config, lp.free, x.data(), all_targets[i], spread);
    });
  };
  update_bias(x0, false);

  // Starts: the configured values, then Sobol points of the (internal) box: the first
  // starts - 1, or with screening the starts - 1 of the first screen_points whose residual-only
  // cost is lowest. A far start costs as many Jacobians as a near one and mostly ends in a local
  // minimum (cost 1e4-1e5 against ~80 on the bundled sweeps); a residual costs a sixth of a
  // Jacobian, so ranking many points by cost is cheap next to one wasted descent.
  const int n_sobol = config.starts - 1;
  const int n_screen = config.screen_points > 0 && n_sobol > 0
                           ? std::max(config.screen_points, n_sobol) : 0;
  std::vector<std::vector<double>> sobol;
  for (const auto& q : SobolPoints(p, n_screen > 0 ? n_screen : n_sobol)) {
    std::vector<double> x(p);
    for (int i = 0; i < p; ++i) x[i] = lp.lower_u[i] + q[i] * (lp.upper_u[i] - lp.lower_u[i]);
    sobol.push_back(x);
  }
  std::vector<std::vector<double>> starts = {x0};
  std::vector<int> screen_rank = {-1};
  if (n_screen > 0) {
    const Clock::time_point ts = Clock::now();
    std::vector<double> cost(sobol.size());
    ParallelFor(static_cast<int>(sobol.size()), config.threads,
                [&](int i) { cost[i] = ScreenCost(lp, sobol[i]); });
    std::vector<int> order(sobol.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return cost[a] < cost[b]; });
    for (int k = 0; k < n_sobol; ++k) {
      starts.push_back(sobol[order[k]]);
      screen_rank.push_back(k);
    }
    fit->timing.screen_s = Seconds(ts);
    fit->timing.screen_evaluations = static_cast<long>(sobol.size() * lp.targets.size());
    if (progress) {
      progress("fit " + lname + ": screened " + std::to_string(sobol.size()) +
               " Sobol points by their residuals (costs " + Fmt(cost[order.front()], 4) + " to " +
               Fmt(cost[order.back()], 4) + "), starting from the " + std::to_string(n_sobol) +
               " cheapest");
    }
  } else {
    for (const auto& x : sobol) {
      starts.push_back(x);
      screen_rank.push_back(-1);
    }
  }
  const int n = static_cast<int>(starts.size());
  const int workers = std::max(1, std::min(config.threads, n));
  const int ceres_threads = std::max(1, config.threads / workers);
  // With start_iterations, every start stops early and only the best continues (below): most of
  // a start's Jacobians go into creeping through the rugged bottom of its basin, which only the
  // best start needs to do.
  const int budget = config.solver.start_iterations > 0
                         ? std::min(config.solver.start_iterations, config.solver.max_iterations)
                         : config.solver.max_iterations;
  fit->starts.resize(n);
  std::mutex mutex;  // guards done, best and the progress line
  int done = 0;
  double best = -1.0;
  ParallelFor(n, workers, [&](int i) {
    StartOutcome o = RunStart(lp, i, starts[i], ceres_threads, budget);
    o.screen_rank = screen_rank[i];
    std::lock_guard<std::mutex> lock(mutex);
    ++done;
    if (!o.failed && (best < 0 || o.cost < best)) best = o.cost;
    if (progress) {
      std::string line = "fit " + lname + ": start " + std::to_string(done) + "/" +
                         std::to_string(n) + " done (" +
                         (o.failed ? "failed" : "cost " + Fmt(o.cost, 6) + ", " +
                                                    std::to_string(o.iterations) + " iterations" +
                                                    (o.converged ? "" : ", not converged")) +
                         "), best cost " + (best < 0 ? std::string("-") : Fmt(best, 6));
      progress(line);
    }
    fit->starts[i] = std::move(o);
  });

  // The best start is the cheapest one whose result replays: Ceres can end a start where only
  // its first evaluation (with derivatives) succeeded and every plain replay failed (the two
  // paths differ, e.g. with closed_form), and then reports a usable solution. Such a start has
  // no rms (its residuals cannot be computed); it is failed, and the next one is tried.
  auto replays = [&](const std::vector<double>& x, std::string* w) {
    for (const SweepTarget& t : lp.targets) {
      std::vector<double> r;
      if (!EvaluateSweep(t, lp.free, x.data(), config.forward, &r, nullptr, w)) return false;
    }
    return true;
  };
  auto internal = [&](const std::vector<double>& si) {
    std::vector<double> u(p);
    for (int i = 0; i < p; ++i) u[i] = lp.free[i].ToInternal(si[i]);
    return u;
  };
  std::vector<int> order;
  for (int i = 0; i < n; ++i) {
    if (!fit->starts[i].failed) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return fit->starts[a].cost < fit->starts[b].cost;
  });
  std::vector<double> xb(p);
  for (int i : order) {
    StartOutcome& o = fit->starts[i];
    std::string w;
    xb = internal(o.final);
    if (replays(xb, &w)) {
      fit->best_start = i;
      break;
    }
    o.failed = true;
    o.converged = false;
    o.message = "the replay at its result failed: " + w;
    if (progress) progress("fit " + lname + ": start " + std::to_string(i + 1) + " failed: " + o.message);
  }
  if (fit->best_start < 0) {
    fit->ok = false;
    fit->message = "every start failed";
    if (!fit->starts.empty() && !fit->starts[0].message.empty()) {
      fit->message += "; the first: " + fit->starts[0].message;
    }
  } else {
    fit->ok = true;
    const StartOutcome& b = fit->starts[fit->best_start];
    fit->cost = b.cost;
    fit->converged = b.converged;
    if (config.noise_bias || config.replay_spread_draws > 0 || config.solver.start_iterations > 0) {
      update_bias(xb, true);
      fit->polish = RunStart(lp, -1, xb, config.threads, config.solver.max_iterations);
      fit->polished = true;
      std::string w;
      if (!fit->polish.failed && !replays(internal(fit->polish.final), &w)) {
        fit->polish.failed = true;
        fit->polish.message = "the replay at its result failed: " + w;
      }
      if (!fit->polish.failed) {
        fit->cost = fit->polish.cost;
        fit->converged = fit->polish.converged;
        xb = internal(fit->polish.final);
      }
      if (progress && config.replay_spread_draws > 0) {
        size_t above = 0, bins = 0;
        for (const SweepTarget& t : lp.targets) {
          above += t.ModelErrorBins().size();
          bins += t.sigma.size() / std::max<size_t>(1, t.features.size());
        }
        progress("fit " + lname + ": replay spread at the best start: " + std::to_string(above) +
                 " of " + std::to_string(bins) + " bins carry a model-error sigma above the data's");
      }
      if (progress) {
        progress("fit " + lname + ": " +
                 (config.noise_bias ? "polished the best start with the noise bias at it"
                                    : "continued the best start") +
                 ": " +
                 (fit->polish.failed ? "failed (" + fit->polish.message + "), keeping the start"
                                     : "cost " + Fmt(fit->cost, 6)));
      }
    }

    // Curves and residuals at the best parameters, fitted and held-out sweeps alike; then the
    // intervals. A profile that finds a lower cost than the fit's restarts the polish there
    // (RestartFromProfile), and the scoring is redone at the new optimum.
    auto score_all = [&](const std::vector<double>& xb) {
      fit->sweeps.clear();
      fit->parameters.clear();
      fit->profiles.clear();
      fit->singular_values.clear();
      fit->correlation.clear();
      fit->heldout_n_residuals = 0;
      fit->covariance_ok = false;
      fit->covariance_message.clear();
      // Curves and residuals at the best parameters, fitted and held-out sweeps alike.
      ForwardOptions fwd = config.forward;
      fwd.orbit_revs = config.orbit_revs;
      fwd.full_spectrum = true;
      double ss = 0.0, hss = 0.0;
      auto score = [&](const SweepTarget& t, bool is_held) {
        SweepFit sf;
        sf.name = t.sweep->name;
        sf.heldout = is_held;
        sf.irregular_bins = t.irregular_bins();
        sf.sigma = t.sigma;
        sf.sigma_model = t.sigma_model;
        sf.model_error_bins = t.ModelErrorBins();
        std::string w;
        ForwardResult fr;
        sf.ok = EvaluateSweep(t, lp.free, xb.data(), fwd, &sf.residuals, &fr, &w);
        sf.message = w;
        sf.fitted = std::move(fr.features);
        sf.orbits = std::move(fr.orbits);
        sf.spectra = std::move(fr.spectra);
        if (sf.ok) {
          double s2 = 0.0;
          for (double r : sf.residuals) s2 += r * r;
          sf.rms = std::sqrt(s2 / std::max<size_t>(1, sf.residuals.size()));
          (is_held ? hss : ss) += s2;
          const size_t nf = t.features.size();
          sf.feature_rms.assign(nf, 0.0);
          for (size_t b2 = 0; b2 < sf.fitted.size(); ++b2) {
            for (size_t f = 0; f < nf; ++f) {
              const double d = sf.residuals[b2 * nf + f] / t.scale[b2 * nf + f];
              sf.feature_rms[f] += FeatureToUser(t.features[f], d) * FeatureToUser(t.features[f], d);
            }
          }
          for (double& v : sf.feature_rms) v = std::sqrt(v / std::max<size_t>(1, sf.fitted.size()));
        }
        fit->sweeps.push_back(std::move(sf));
      };
      for (const SweepTarget& t : lp.targets) score(t, false);
      for (const SweepTarget& t : held) {
        score(t, true);
        fit->heldout_n_residuals += t.num_residuals();
      }
      // A sweep that could not be replayed has no residuals: an rms over the others (or 0 over
      // none) would claim a fit that was never measured. NaN is written as null.
      bool fitted_ok = true, held_ok = true;
      for (const SweepFit& sf : fit->sweeps) (sf.heldout ? held_ok : fitted_ok) &= sf.ok;
      fit->rms = fitted_ok ? std::sqrt(ss / std::max(1, fit->n_residuals))
                           : std::numeric_limits<double>::quiet_NaN();
      if (!held.empty()) {
        fit->heldout_rms = held_ok ? std::sqrt(hss / std::max(1, fit->heldout_n_residuals))
                                   : std::numeric_limits<double>::quiet_NaN();
      }
      Uncertainty(lp, xb, fit);
      fit->model_error_penalty = 0.0;
      for (const SweepTarget& t : lp.targets) {
        for (size_t i = 0; i < t.sigma.size(); ++i) {
          fit->model_error_penalty += 2.0 * std::log(t.sigma[i] / t.sigma_data[i]);
        }
      }
      Profiles(lp, law, fitted, xb, progress, fit);
    };
    score_all(xb);
    for (int restart = 0; restart < config.uncertainty.profile_restarts; ++restart) {
      auto nuisance = [&](const std::vector<double>& x) { update_bias(x, true); };
      if (!RestartFromProfile(lp, all_targets, nuisance, progress, fit, &xb)) break;
      score_all(xb);
    }
  }
  // Fixed parameters the law has, from the first sweep's model (m, c, k, d from the files).
  Model base = lp.targets.front().base;
  for (const std::string& name : ParameterNames()) {
    if (!LawHasParameter(law, name)) continue;
    bool is_free = false;
    for (const FreeParameter& f : lp.free) is_free = is_free || f.name == name;
    if (is_free) continue;
    ParameterEstimate e;
    e.name = name;
    e.unit = std::string(ParameterUnit(name));
    e.value = *FindParameter(base, name);
    e.reason = LawUsesParameter(config, law, name) ? "fixed" : "fixed (no effect in this law)";
    if (name == "d" || name == "m" || name == "c" || name == "k") {
      const auto& s = config.parameters.at(name);
      if (!s.value) e.reason = "fixed (from the files; the first sweep's value)";
    }
    fit->parameters.push_back(e);
  }
  fit->timing.wall_s = Seconds(t0);
  fit->timing.residual_evaluations = lp.counters.residual_evaluations;
  fit->timing.jacobian_evaluations = lp.counters.jacobian_evaluations;
  fit->timing.failed_evaluations = lp.counters.failures;
  fit->timing.dropped_bins = lp.counters.dropped_bins;
  fit->timing.residual_s = lp.counters.residual_ns * 1e-9;
  fit->timing.jacobian_s = lp.counters.jacobian_ns * 1e-9;
  return true;
}

}  // namespace rubid
