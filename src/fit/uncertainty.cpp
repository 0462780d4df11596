#include "uncertainty.h"

#include <cmath>

#include "rubid/util/format.h"
#include "rubid/util/units.h"

namespace rubid::internal {
namespace {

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

// Directions the features do not see (singular values below the null-space tolerance): the
// parameters that make them up get the reason.
void NullSpaceReasons(const LawProblem& lp, const Eigen::JacobiSVD<Eigen::MatrixXd>& svd,
                      std::vector<std::string>* reasons) {
  const UncertaintySettings& u = lp.config->uncertainty;
  const int p = static_cast<int>(lp.free.size());
  const Eigen::VectorXd sv = svd.singularValues();
  const double smax = sv.size() > 0 ? sv[0] : 0.0;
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
                      FormatG(smax > 0 ? sk / smax : 0.0, 2) + " of the largest)";
      if (members.size() > 1) {
        r += ": only a combination with";
        for (int j : members) {
          if (j != i) r += " " + lp.free[j].name;
        }
        r += " is determined";
      } else {
        r += ": the features do not change with it";
      }
      if ((*reasons)[i].empty()) (*reasons)[i] = r + Advice(*lp.config, lp.free[i].name);
    }
  }
}

// Covariance (J^T J)^+ by Ceres, dropping directions below the null-space tolerance, scaled by
// max(1, chi2 / dof): the standard errors in internal coordinates (-1 where there is none).
void CovarianceStdErrors(LawProblem& lp, const std::vector<double>& x, LawFit* fit,
                         std::vector<double>* s_u, std::vector<std::string>* reasons) {
  const FitConfig& c = *lp.config;
  const UncertaintySettings& u = c.uncertainty;
  const int p = static_cast<int>(lp.free.size());
  std::vector<double> xc = x;
  StartLog log;
  ceres::Problem problem;
  AddSweepResiduals(lp, xc, &log, false, &problem);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  co.min_reciprocal_condition_number = u.null_space_tolerance * u.null_space_tolerance;
  co.num_threads = c.threads;  // the Jacobian's sweeps (residual blocks) in parallel
  ceres::Covariance cov(co);
  std::vector<double> C(p * p, 0.0);
  const double* block = xc.data();
  if (!cov.Compute(std::vector<const double*>{block}, &problem) ||
      !cov.GetCovarianceBlock(block, block, C.data())) {
    fit->covariance_message = "ceres::Covariance failed (" +
                              (log.last_failure.empty() ? std::string("rank-deficient Jacobian")
                                                        : log.last_failure) + ")";
    for (int i = 0; i < p; ++i) {
      if ((*reasons)[i].empty()) (*reasons)[i] = "no uncertainty: " + fit->covariance_message;
    }
    return;
  }
  fit->covariance_ok = true;
  const int dof = fit->n_residuals - p;
  const double chi2 = fit->rms * fit->rms * fit->n_residuals;
  fit->covariance_scale = u.scale_by_residual && dof > 0 ? std::max(1.0, chi2 / dof) : 1.0;
  fit->correlation.assign(p, std::vector<double>(p, 0.0));
  for (int i = 0; i < p; ++i) {
    (*s_u)[i] = std::sqrt(std::max(0.0, C[i * p + i] * fit->covariance_scale));
    for (int j = 0; j < p; ++j) {
      const double d = std::sqrt(C[i * p + i] * C[j * p + j]);
      fit->correlation[i][j] = d > 0 ? C[i * p + j] / d : (i == j ? 1.0 : 0.0);
    }
  }
}

// Why free parameter i at internal x has no trustworthy interval, beyond the reason it already
// has: on a bound, a fit that does not reach the noise, a relative standard error too large.
std::string FlagReason(const LawProblem& lp, int i, const std::vector<double>& x, double s_u,
                       double value, double rms) {
  const UncertaintySettings& u = lp.config->uncertainty;
  const FreeParameter& f = lp.free[i];
  const std::string unit(ParameterUnit(f.name));
  // On a bound: the optimum lies outside, the interval means nothing.
  if (!f.periodic) {
    const double span = lp.upper_u[i] - lp.lower_u[i];
    if (x[i] - lp.lower_u[i] <= u.bound_tolerance * span) {
      return "at its lower bound " + FormatG(f.lower, 4) + " " + unit + " (the data want it lower)";
    }
    if (lp.upper_u[i] - x[i] <= u.bound_tolerance * span) {
      return "at its upper bound " + FormatG(f.upper, 4) + " " + unit + " (the data want it higher)";
    }
  }
  if (!(rms <= u.max_rms)) {
    return "the fit does not reach the noise (weighted rms " + FormatG(rms, 3) + " > " +
           FormatG(u.max_rms, 3) + "): an interval about this minimum would hold nothing";
  }
  if (s_u >= 0) {
    const double rel = f.log ? s_u : s_u / std::max(std::abs(value), 0.1 * (f.upper - f.lower));
    if (!(rel <= u.max_relative_stderr)) {
      return "relative standard error " + FormatG(100 * rel, 3) + " % exceeds " +
             FormatG(100 * u.max_relative_stderr, 3) + " %" + Advice(*lp.config, f.name);
    }
  }
  return "";
}

// The estimate of free parameter i at internal x, its standard error s_u (internal, -1: none)
// as a 95 % interval in SI, and its identifiability.
ParameterEstimate EstimateOf(const LawProblem& lp, int i, const std::vector<double>& x,
                             double s_u, std::string reason, double rms) {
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
  if (reason.empty()) reason = FlagReason(lp, i, x, s_u, e.value, rms);
  if (s_u >= 0) {
    if (f.log) {
      e.std_error = (e.value + f.offset) * s_u;  // delta method
      e.ci_lower = std::exp(x[i] - 1.96 * s_u) - f.offset;
      e.ci_upper = std::exp(x[i] + 1.96 * s_u) - f.offset;
    } else {
      e.std_error = s_u;
      e.ci_lower = e.value - 1.96 * s_u;
      e.ci_upper = e.value + 1.96 * s_u;
    }
    // The bounds are physical (nu <= 1, db >= 0): no value past them is plausible, so the
    // interval stops there, and says so.
    if (!f.periodic && (e.ci_lower < f.lower || e.ci_upper > f.upper)) {
      e.ci_lower = std::max(e.ci_lower, f.lower);
      e.ci_upper = std::min(e.ci_upper, f.upper);
      e.ci_clipped = true;
    }
  }
  e.identifiable = reason.empty() && s_u >= 0;
  if (!e.identifiable) {
    e.reason = reason.empty() ? "no standard error" : reason;
    e.std_error = -1.0;  // say so rather than print a number
  }
  return e;
}

}  // namespace

void Uncertainty(LawProblem& lp, const std::vector<double>& x, LawFit* fit) {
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
    for (int k = 0; k < svd.singularValues().size(); ++k) {
      fit->singular_values.push_back(svd.singularValues()[k]);
    }
    NullSpaceReasons(lp, svd, &reasons);
    CovarianceStdErrors(lp, x, fit, &s_u, &reasons);
  }
  for (int i = 0; i < p; ++i) {
    fit->parameters.push_back(EstimateOf(lp, i, x, s_u[i], reasons[i], fit->rms));
  }
}

void Profiles(LawProblem& lp, const std::vector<FitSweep>& fitted, const std::vector<double>& xb,
              const ProgressFn& progress, LawFit* fit) {
  const FitConfig& c = *lp.config;
  const ContactLaw law = lp.law;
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
    o.own_nuisance = c.uncertainty.profile_own_spread;
    o.local_scan = c.uncertainty.profile_local_scan;
    o.local_span = c.uncertainty.profile_local_span;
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
                              (prof.lower_found ? FormatG(prof.lower, 4) : std::string("-")) + ", " +
                              (prof.upper_found ? FormatG(prof.upper, 4) : std::string("-")) + "] " +
                              std::string(ParameterUnit(name)) +
                              (prof.message.empty() ? "" : "; " + prof.message)
                        : "failed: " + prof.message) +
               " (" + FormatG(prof.wall_s, 3) + " s)");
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

}  // namespace rubid::internal
