#include "rubid/rank/rank.h"

#include <gsl/gsl_cdf.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <set>

namespace rubid {

std::string_view CriterionName(RankCriterion c) {
  switch (c) {
    case RankCriterion::kRms: return "rms";
    case RankCriterion::kHeldoutRms: return "heldout_rms";
    case RankCriterion::kAic: return "aic";
    case RankCriterion::kAicc: return "aicc";
    case RankCriterion::kBic: return "bic";
  }
  return "?";
}

bool ParseCriterion(std::string_view text, RankCriterion* c) {
  for (RankCriterion k : {RankCriterion::kRms, RankCriterion::kHeldoutRms, RankCriterion::kAic,
                          RankCriterion::kAicc, RankCriterion::kBic}) {
    if (text == CriterionName(k)) {
      *c = k;
      return true;
    }
  }
  return false;
}

bool RankOptions::IsValid(std::string* why) const {
  if (!(tie_tolerance >= 0.0 && tie_tolerance < 1.0)) {
    if (why) *why = "RankOptions.tie_tolerance must be in [0, 1), got " + std::to_string(tie_tolerance);
    return false;
  }
  if (!(within_noise_rms > 0.0 && std::isfinite(within_noise_rms))) {
    if (why) *why = "RankOptions.within_noise_rms must be finite and > 0, got " + std::to_string(within_noise_rms);
    return false;
  }
  if (!(far_rms >= within_noise_rms && std::isfinite(far_rms))) {
    if (why) *why = "RankOptions.far_rms must be finite and >= within_noise_rms, got " + std::to_string(far_rms);
    return false;
  }
  if (!(nested_lr_limit > 0.0 && std::isfinite(nested_lr_limit))) {
    if (why) *why = "RankOptions.nested_lr_limit must be finite and > 0, got " + std::to_string(nested_lr_limit);
    return false;
  }
  return misfit.IsValid(why);
}

bool LawNests(std::string_view wider, std::string_view narrower) {
  return !NestingParameter(wider, narrower).empty();
}

std::string_view NestingParameter(std::string_view wider, std::string_view narrower) {
  if (wider == "kelvin-voigt" && narrower == "piecewise") return "Cc";  // N = max(0, K_c δ + C_c δ̇)
  if (wider == "kelvin-voigt" && narrower == "rebound") return "Kc";    // an impact as K_c -> inf
  return {};
}

std::string_view NestingStatement(std::string_view wider, std::string_view narrower) {
  const std::string_view p = NestingParameter(wider, narrower);
  if (p == "Cc") return "with C_c = 0";
  if (p == "Kc") return "in its stiff limit (K_c → ∞ at a fixed damping ratio, μ = 0)";
  return {};
}

double NestedLrLimit(double limit_one_degree, int degrees) {
  if (degrees == 1) return limit_one_degree;  // bit for bit what the options say
  return gsl_cdf_chisq_Pinv(gsl_cdf_chisq_P(limit_one_degree, 1.0), static_cast<double>(degrees));
}

double NestedLikelihoodRatio(double minus_2_log_l_narrow, double minus_2_log_l_wide, double wide_rms) {
  return (minus_2_log_l_narrow - minus_2_log_l_wide) / std::max(1.0, wide_rms * wide_rms);
}

double NestedLikelihoodRatio(const RankInput& g, const RankInput& w) {
  return NestedLikelihoodRatio(g.n_residuals * g.rms * g.rms + g.model_error_penalty,
                               w.n_residuals * w.rms * w.rms + w.model_error_penalty, w.rms);
}

std::string_view FitQualityName(FitQuality q) {
  switch (q) {
    case FitQuality::kWithinNoise: return "within the noise";
    case FitQuality::kNotWithinNoise: return "not within the noise";
    case FitQuality::kFarFromNoise: return "far from the noise";
  }
  return "?";
}

double Aic(double sum_squares, int k) { return sum_squares + 2.0 * k; }

double Aicc(double sum_squares, int k, int n) {
  const int dof = n - k - 1;
  if (dof <= 0) return std::numeric_limits<double>::infinity();
  return Aic(sum_squares, k) + 2.0 * k * (k + 1.0) / dof;
}

double Bic(double sum_squares, int k, int n) { return sum_squares + k * std::log(double(n)); }

std::string_view EvidenceLabel(double delta) {
  const double d = std::abs(delta);
  if (d < 2.0) return "inconclusive";
  if (d < 6.0) return "positive";
  if (d < 10.0) return "strong";
  return "decisive";
}

namespace {

double CriterionValue(const RankEntry& e, RankCriterion c) {
  switch (c) {
    case RankCriterion::kRms: return e.rms;
    case RankCriterion::kHeldoutRms: return *e.heldout_rms;
    case RankCriterion::kAic: return e.aic;
    case RankCriterion::kAicc: return e.aicc;
    case RankCriterion::kBic: return e.bic;
  }
  return e.rms;
}

bool Tied(double a, double b, double tol) {
  if (a == b) return true;  // also equal infinities
  if (!std::isfinite(a) || !std::isfinite(b)) return false;
  return std::abs(a - b) <= tol * std::max(std::abs(a), std::abs(b));
}

bool CheckFit(const RankInput& f, std::size_t i, const RankOptions& options, std::string* why) {
  const std::string who = "fit " + std::to_string(i) + " (law '" + f.law + "'): ";
  auto fail = [&](const std::string& msg) {
    if (why) *why = who + msg;
    return false;
  };
  if (f.law.empty()) return fail("law name is empty");
  if (!(std::isfinite(f.cost) && f.cost >= 0)) return fail("cost must be finite and >= 0, got " + std::to_string(f.cost));
  if (!(std::isfinite(f.rms) && f.rms >= 0)) return fail("rms must be finite and >= 0, got " + std::to_string(f.rms));
  if (f.n_residuals < 1) return fail("n_residuals must be >= 1, got " + std::to_string(f.n_residuals));
  if (f.n_parameters < 0) return fail("n_parameters must be >= 0, got " + std::to_string(f.n_parameters));
  if (f.heldout_rms && !(std::isfinite(*f.heldout_rms) && *f.heldout_rms >= 0)) {
    return fail("heldout_rms must be finite and >= 0, got " + std::to_string(*f.heldout_rms));
  }
  if (options.criterion == RankCriterion::kHeldoutRms && !f.heldout_rms) {
    return fail("no heldout_rms, but the ranking is by held-out rms");
  }
  return true;
}

// The likelihood-ratio test of the first two laws when one nests the other with one or two extra
// free parameters (the limit at the significance of the 3.84 of chi^2(1)); nothing otherwise.
std::optional<NestedTest> NestedTestOfFirstTwo(const std::vector<RankEntry>& entries,
                                               const RankOptions& options) {
  if (entries.size() < 2) return std::nullopt;
  const RankEntry* narrow = &entries[0];
  const RankEntry* wide = &entries[1];
  if (!LawNests(wide->law, narrow->law)) std::swap(narrow, wide);
  const int degrees = wide->n_parameters - narrow->n_parameters;
  if (!LawNests(wide->law, narrow->law) || degrees < 1 || degrees > 2) return std::nullopt;
  NestedTest t;
  t.narrower = narrow->law;
  t.wider = wide->law;
  t.parameter = std::string(NestingParameter(t.wider, t.narrower));
  t.symbol = t.parameter == "Cc" ? "C_c" : "finite K_c";
  t.degrees = degrees;
  t.likelihood_ratio = NestedLikelihoodRatio(narrow->minus_2_log_l, wide->minus_2_log_l, wide->rms);
  t.limit = NestedLrLimit(options.nested_lr_limit, degrees);
  t.wider_needed = !(t.likelihood_ratio < t.limit);
  return t;
}

}  // namespace

bool RankLaws(const std::vector<RankInput>& fits, const RankOptions& options, Ranking* ranking,
              std::string* why) {
  if (!options.IsValid(why)) return false;
  if (fits.empty()) {
    if (why) *why = "no fits to rank";
    return false;
  }
  std::set<std::string> seen;
  for (std::size_t i = 0; i < fits.size(); ++i) {
    if (!CheckFit(fits[i], i, options, why)) return false;
    if (!seen.insert(fits[i].law).second) {
      if (why) *why = "law '" + fits[i].law + "' appears twice";
      return false;
    }
  }
  std::vector<RankEntry> entries;
  for (const RankInput& f : fits) {
    RankEntry e;
    e.law = f.law;
    e.rms = f.rms;
    e.heldout_rms = f.heldout_rms;
    // sum r^2 from the rms, not from the cost: with a robust loss the cost is 0.5 sum rho(r^2),
    // but the likelihood of Gaussian noise wants sum r^2 (with the trivial loss they agree).
    const double ss = f.n_residuals * f.rms * f.rms + f.model_error_penalty;
    e.minus_2_log_l = ss;
    e.aic = Aic(ss, f.n_parameters);
    e.aicc = Aicc(ss, f.n_parameters, f.n_residuals);
    e.bic = Bic(ss, f.n_parameters, f.n_residuals);
    e.n_residuals = f.n_residuals;
    e.n_parameters = f.n_parameters;
    e.converged = f.converged;
    entries.push_back(e);
  }
  double min_aic = entries[0].aic, min_bic = entries[0].bic;
  for (const auto& e : entries) {
    min_aic = std::min(min_aic, e.aic);
    min_bic = std::min(min_bic, e.bic);
  }
  double weight_sum = 0.0;
  for (auto& e : entries) {
    e.delta_aic = e.aic - min_aic;
    e.delta_bic = e.bic - min_bic;
    e.akaike_weight = std::exp(-0.5 * e.delta_aic);  // the best has weight 1 before normalising
    weight_sum += e.akaike_weight;
  }
  for (auto& e : entries) e.akaike_weight /= weight_sum;

  // Stable sort keeps input order as the last tie-break.
  std::stable_sort(entries.begin(), entries.end(), [&](const RankEntry& a, const RankEntry& b) {
    const double va = CriterionValue(a, options.criterion), vb = CriterionValue(b, options.criterion);
    if (!Tied(va, vb, options.tie_tolerance)) return va < vb;
    if (!Tied(a.aic, b.aic, options.tie_tolerance)) return a.aic < b.aic;
    return a.n_parameters < b.n_parameters;
  });
  for (std::size_t i = 0; i < entries.size(); ++i) entries[i].rank = static_cast<int>(i) + 1;

  ranking->criterion = options.criterion;
  ranking->within_noise_rms = options.within_noise_rms;
  ranking->far_rms = options.far_rms;
  const double best_rms = entries.front().rms;
  ranking->quality = best_rms <= options.within_noise_rms ? FitQuality::kWithinNoise
                     : best_rms <= options.far_rms        ? FitQuality::kNotWithinNoise
                                                          : FitQuality::kFarFromNoise;
  ranking->entries = std::move(entries);
  ranking->nested = ranking->RelativeOnly() ? std::nullopt : NestedTestOfFirstTwo(ranking->entries, options);
  ranking->best = ranking->nested ? ranking->nested->Preferred() : ranking->entries.front().law;
  ranking->verdict = Verdict(*ranking);
  return true;
}

namespace {

// The verdict when no law explains the data to within the noise: the factor, and the order as
// relative only (the evidence scale assumes that one of the laws is right).
std::string MisfitVerdict(const Ranking& ranking) {
  const RankEntry& best = ranking.entries[0];
  const std::string factor = FormatSignificant(best.rms);
  std::string line = "no law explains the data to within the noise: ";
  if (ranking.entries.size() == 1) {
    line += "only " + best.law + " was fitted, and it misfits by " + factor +
            " × the noise (weighted rms " + factor;
  } else {
    const RankEntry& second = ranking.entries[1];
    line += "the best, " + best.law + ", misfits by " + factor + " × the noise (weighted rms " +
            factor + " vs " + second.law + " " + FormatSignificant(second.rms);
    if (best.heldout_rms && second.heldout_rms) {
      line += ", held-out rms " + FormatSignificant(*best.heldout_rms) + " vs " +
              FormatSignificant(*second.heldout_rms);
    }
  }
  if (ranking.entries.size() == 1 && best.heldout_rms) {
    line += ", held-out rms " + FormatSignificant(*best.heldout_rms);
  }
  line += ")";
  if (ranking.quality == FitQuality::kFarFromNoise) line += ", far from it";
  if (ranking.entries.size() > 1) {
    const RankEntry& second = ranking.entries[1];
    const double d_aic = second.aic - best.aic;
    line += "; the ranking is relative only (";
    line += d_aic >= 0 ? "AIC difference " + FormatSignificant(d_aic)
                       : "AIC prefers " + second.law + " by " + FormatSignificant(-d_aic);
    line += ", no evidence label: it assumes a law that fits)";
  }
  if (!best.converged) line += " (" + best.law + "'s solver did not converge)";
  return line;
}

// The AIC difference of `first` over `other` (signed so that > 0 favours first) with its
// evidence label: "AIC difference 310 — decisive", or "[but ]AIC prefers other by 3.1 — positive".
std::string AicClause(const RankEntry& first, const RankEntry& other, const std::string& but) {
  const double d_aic = other.aic - first.aic;
  if (d_aic >= 0) return "AIC difference " + FormatSignificant(d_aic) + " — " + std::string(EvidenceLabel(d_aic));
  return but + "AIC prefers " + other.law + " by " + FormatSignificant(-d_aic) + " — " +
         std::string(EvidenceLabel(d_aic));
}

const RankEntry& EntryOf(const Ranking& ranking, const std::string& law) {
  for (const RankEntry& e : ranking.entries)
    if (e.law == law) return e;
  return ranking.entries.front();  // not reached: the nested pair is among the entries
}

// The verdict of a nested pair: the likelihood-ratio test names the law (the wider one only when
// its extra parameter is needed), the AIC evidence is against the best law outside the pair.
std::string NestedVerdict(const Ranking& ranking) {
  const NestedTest& t = *ranking.nested;
  const RankEntry& pref = EntryOf(ranking, t.Preferred());
  const RankEntry& other = EntryOf(ranking, t.wider_needed ? t.narrower : t.wider);
  const std::string lr = FormatSignificant(t.likelihood_ratio), limit = FormatSignificant(t.limit);
  std::string line = pref.law + " explains the data best: ";
  if (t.wider_needed) {
    line += "its " + t.symbol + " improves the fit over " + t.narrower + " (likelihood ratio " + lr +
            (t.likelihood_ratio > t.limit ? " > " : " = ") + limit;
  } else {
    line += t.wider + "'s " + t.symbol + " does not improve the fit (likelihood ratio " + lr + " < " + limit;
  }
  line += std::string(t.degrees == 1 ? " for one extra parameter" : " for two extra parameters") + "; rms " + FormatSignificant(pref.rms) + " vs " + FormatSignificant(other.rms);
  if (pref.heldout_rms && other.heldout_rms) {
    line += ", held-out rms " + FormatSignificant(*pref.heldout_rms) + " vs " + FormatSignificant(*other.heldout_rms);
  }
  const double d_aic = other.aic - pref.aic;
  line += d_aic >= 0 ? ", AIC difference " + FormatSignificant(d_aic)
                     : ", AIC prefers " + other.law + " by " + FormatSignificant(-d_aic);
  line += ")";
  const std::string& first = ranking.entries.front().law;
  if (first != pref.law) {
    line += "; " + first + " ranks first by " + std::string(CriterionName(ranking.criterion)) + ", " +
            pref.law + (t.wider_needed ? " is named for the likelihood ratio" : " is named for parsimony");
  }
  if (ranking.entries.size() > 2) {
    const RankEntry& next = ranking.entries[2];
    line += "; against " + next.law + " (rms " + FormatSignificant(next.rms) + "): " + AicClause(pref, next, "");
  }
  if (!pref.converged) line += " (" + pref.law + "'s solver did not converge)";
  return line;
}

}  // namespace

std::string Verdict(const Ranking& ranking) {
  if (ranking.entries.empty()) return "no laws were fitted";
  if (ranking.RelativeOnly()) return MisfitVerdict(ranking);
  if (ranking.nested) return NestedVerdict(ranking);
  const RankEntry& best = ranking.entries[0];
  const bool by_heldout = ranking.criterion == RankCriterion::kHeldoutRms;
  std::string line;
  if (ranking.entries.size() == 1) {
    line = "only " + best.law + " was fitted: rms " + FormatSignificant(best.rms);
    if (best.heldout_rms) line += ", held-out rms " + FormatSignificant(*best.heldout_rms);
    line += " (nothing to compare with)";
  } else {
    const RankEntry& second = ranking.entries[1];
    const std::string crit = std::string(CriterionName(ranking.criterion));
    const bool tie = Tied(CriterionValue(best, ranking.criterion),
                          CriterionValue(second, ranking.criterion), 1e-3);
    if (tie) {
      const char* on = !Tied(best.aic, second.aic, 1e-9)            ? "on AIC"
                       : best.n_parameters < second.n_parameters ? "for fewer parameters"
                                                                 : "by input order";
      line = best.law + " and " + second.law + " fit equally well (" + crit + " " +
             FormatSignificant(CriterionValue(best, ranking.criterion)) + " both); " + best.law +
             " is ranked first " + on;
    } else {
      line = best.law + " explains the data best: ";
      if (by_heldout) {
        line += "held-out rms " + FormatSignificant(*best.heldout_rms) + " vs " + second.law + " " +
                FormatSignificant(*second.heldout_rms) + "; rms " + FormatSignificant(best.rms) +
                " vs " + FormatSignificant(second.rms);
      } else if (ranking.criterion == RankCriterion::kRms) {
        line += "rms " + FormatSignificant(best.rms) + " vs " + second.law + " " +
                FormatSignificant(second.rms);
        if (best.heldout_rms && second.heldout_rms) {
          line += ", held-out rms " + FormatSignificant(*best.heldout_rms) + " vs " +
                  FormatSignificant(*second.heldout_rms);
        }
      } else {
        line += crit + " " + FormatSignificant(CriterionValue(best, ranking.criterion)) + " vs " +
                second.law + " " + FormatSignificant(CriterionValue(second, ranking.criterion)) +
                "; rms " + FormatSignificant(best.rms) + " vs " + FormatSignificant(second.rms);
      }
    }
    line += "; " + AicClause(best, second, "but ");
    const double d_aic = second.aic - best.aic;
    const double d_bic = second.bic - best.bic;
    if ((d_bic < 0) != (d_aic < 0) && std::abs(d_bic) >= 2.0) {
      line += d_bic < 0 ? "; BIC prefers " + second.law + " by " + FormatSignificant(-d_bic)
                        : "; BIC prefers " + best.law + " by " + FormatSignificant(d_bic);
    }
  }
  if (!best.converged) line += " (" + best.law + "'s solver did not converge)";
  return line;
}

}  // namespace rubid
