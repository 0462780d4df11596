#include "rubid/rank/misfit.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "rubid/rank/rank.h"

namespace rubid {

bool MisfitOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = "MisfitOptions." + m;
    return false;
  };
  if (worst_bins < 0) return fail("worst_bins must be >= 0");
  if (!(start_max_share > 0.0 && start_max_share < 1.0)) return fail("start_max_share must be in (0, 1)");
  if (!(concentration_ratio > 1.0)) return fail("concentration_ratio must be > 1");
  if (!(broad_share >= 0.0 && broad_share <= 1.0)) return fail("broad_share must be in [0, 1]");
  if (!(phase_bin_share > 0.0 && phase_bin_share <= 1.0)) return fail("phase_bin_share must be in (0, 1]");
  if (!(isolated_max_share_of_bins > 0.0 && isolated_max_share_of_bins < 1.0))
    return fail("isolated_max_share_of_bins must be in (0, 1)");
  if (!(isolated_neighbour_ratio > 1.0)) return fail("isolated_neighbour_ratio must be > 1");
  if (!(isolated_share > 0.0 && isolated_share <= 1.0)) return fail("isolated_share must be in (0, 1]");
  if (!(near_critical_band > 0.0 && near_critical_band < 1.0)) return fail("near_critical_band must be in (0, 1)");
  if (!(min_share >= 0.0 && min_share <= 1.0)) return fail("min_share must be in [0, 1]");
  return true;
}

bool RubbingBin(double mean_y_um, double pp_y_um, double clearance_um, double tolerance_um) {
  // A negative mean does not lower the top: the rub pushes the shaft away from the stop, and a
  // rubbing orbit is not symmetric about its mean (on the bundled 0.1 mm sweeps mean + pp/2 reads
  // 75-86 um in bins whose pk-pk y, 205-245 um, only an orbit at the stop has).
  const double mean = std::isfinite(mean_y_um) ? std::max(mean_y_um, 0.0) : 0.0;
  return std::isfinite(pp_y_um) && clearance_um > 0 && mean + 0.5 * pp_y_um >= clearance_um - tolerance_um;
}

namespace {

std::string Sig(double v, int digits = 3) { return FormatSignificant(v, digits); }
std::string Pct(double share) { return Sig(100.0 * share, 2) + " %"; }

bool IsPhase(const std::string& column) { return column.rfind("phase", 0) == 0; }
bool IsPkPk(const std::string& column) { return column.rfind("pp_", 0) == 0; }

// A fitted bin with its sum of squared residuals, for the diagnostics.
struct BinRef {
  const MisfitSweepInput* sweep;
  const MisfitBin* bin;
  int position;  // in the sweep's bin list (0 = the first bin of the record)
  double ss = 0.0;
  int n = 0;
};

struct Split {
  double ss_in = 0, ss_out = 0;
  int n_in = 0, n_out = 0, bins_in = 0, bins_out = 0;
  double RmsIn() const { return n_in ? std::sqrt(ss_in / n_in) : 0.0; }
  double RmsOut() const { return n_out ? std::sqrt(ss_out / n_out) : 0.0; }
};

Split SplitBins(const std::vector<BinRef>& bins, const std::function<bool(const BinRef&)>& in) {
  Split s;
  for (const BinRef& b : bins) {
    if (b.n == 0) continue;
    if (in(b)) s.ss_in += b.ss, s.n_in += b.n, ++s.bins_in;
    else s.ss_out += b.ss, s.n_out += b.n, ++s.bins_out;
  }
  return s;
}

// The bins "hold" the misfit: above the noise, and concentration_ratio x the rms of the others.
bool Holds(const Split& s, const MisfitOptions& o, double within_noise, double total_ss) {
  return s.n_in > 0 && s.n_out > 0 && s.RmsIn() > within_noise &&
         s.RmsIn() >= o.concentration_ratio * s.RmsOut() && total_ss > 0 &&
         s.ss_in / total_ss >= o.min_share;
}

std::string SplitBasis(const Split& s, const std::string& in, const std::string& out, double total_ss) {
  return in + " (" + std::to_string(s.bins_in) + " bins): weighted rms " + Sig(s.RmsIn()) +
         ", against " + Sig(s.RmsOut()) + " in " + out + " (" + std::to_string(s.bins_out) +
         " bins); " + Pct(s.ss_in / total_ss) + " of the fitted Σr²";
}

// The rms of the other sweeps' bins (same clearance) at the speeds [lo, hi]; nullopt when
// none covers them.
std::optional<double> OthersAt(const std::vector<BinRef>& bins, const MisfitSweepInput* own, double lo,
                               double hi) {
  double ss = 0;
  int n = 0;
  for (const BinRef& b : bins) {
    if (b.sweep == own || b.n == 0 || b.bin->speed_rpm < lo || b.bin->speed_rpm > hi) continue;
    if (std::abs(b.sweep->clearance_m - own->clearance_m) > 1e-3 * own->clearance_m) continue;
    ss += b.ss, n += b.n;
  }
  if (n == 0) return std::nullopt;
  return std::sqrt(ss / n);
}

// The leading run of a sweep's bins that holds its misfit: the prefix (at most start_max_share
// of the bins) whose rms is above the noise and the largest multiple, at least
// concentration_ratio, of the rest's. 0 when there is none.
int LeadingRun(const std::vector<BinRef>& own, const MisfitOptions& o, double noise, Split* best) {
  double ss_all = 0;
  int n_all = 0;
  for (const BinRef& b : own) ss_all += b.ss, n_all += b.n;
  double ss = 0, best_ratio = 0;
  int n = 0, run = 0;
  if (own.empty() || own[0].n == 0 || !(std::sqrt(own[0].ss / own[0].n) > noise)) return 0;  // it must start at the start
  const int max_len = static_cast<int>(o.start_max_share * own.size());
  for (int len = 1; len <= max_len; ++len) {
    ss += own[len - 1].ss, n += own[len - 1].n;
    if (n == 0 || n == n_all) continue;
    Split s;
    s.ss_in = ss, s.n_in = n, s.bins_in = len;
    s.ss_out = ss_all - ss, s.n_out = n_all - n, s.bins_out = static_cast<int>(own.size()) - len;
    const double ratio = s.RmsOut() > 0 ? s.RmsIn() / s.RmsOut() : 1e300;
    if (s.RmsIn() > noise && ratio >= o.concentration_ratio && ratio > best_ratio) {
      best_ratio = ratio, run = len, *best = s;
    }
  }
  return run;
}

// Start state: a leading run of bins of a sweep misfits, the rest of it does not, and other
// sweeps at the same clearance fit at those speeds (else the misfit follows the speed, not the
// start). Returns, per fitted sweep, the length of the run it explains (0: none).
std::vector<int> StartState(const std::vector<BinRef>& bins, const std::vector<const MisfitSweepInput*>& fitted,
                            const MisfitOptions& o, double noise, double total, MisfitAnalysis* a) {
  std::vector<int> runs(fitted.size(), 0);
  std::string basis;
  double ss = 0;
  for (std::size_t k = 0; k < fitted.size(); ++k) {
    const MisfitSweepInput* sw = fitted[k];
    std::vector<BinRef> own;
    for (const BinRef& b : bins)
      if (b.sweep == sw) own.push_back(b);
    Split s;
    const int run = LeadingRun(own, o, noise, &s);
    if (run == 0) continue;
    double lo = 1e300, hi = -1e300;
    for (int i = 0; i < run; ++i) lo = std::min(lo, own[i].bin->speed_rpm), hi = std::max(hi, own[i].bin->speed_rpm);
    // Half a bin's spacing either side, from the sweep's own spacing.
    const double w = 0.5 * std::abs(own.back().bin->speed_rpm - own.front().bin->speed_rpm) / (own.size() - 1);
    const std::optional<double> others = OthersAt(bins, sw, lo - w, hi + w);
    if (others && s.RmsIn() < o.concentration_ratio * *others) continue;
    ss += s.ss_in;
    runs[k] = run;
    basis += std::string(basis.empty() ? "" : "; ") + sw->name + ": its first " +
             std::to_string(run) + (run == 1 ? " bin (" : " bins (") + Sig(own[0].bin->speed_rpm, 4) +
             (run > 1 ? "–" + Sig(own[run - 1].bin->speed_rpm, 4) : "") + " rpm) weighted rms " +
             Sig(s.RmsIn()) + ", the other " + std::to_string(s.bins_out) + " " + Sig(s.RmsOut()) +
             (others ? ", the other sweeps at those speeds " + Sig(*others)
                     : ", no other sweep at those speeds");
  }
  if (basis.empty() || ss / total < o.min_share) return std::vector<int>(fitted.size(), 0);
  a->causes.push_back({"start_state",
                       "start state: the misfit sits in the first bins of the sweep — the replay "
                       "did not start as the record did",
                       basis + " (" + Pct(ss / total) + " of the fitted Σr²)",
                       "start the replay from the record's own state ([simulation] start_state = "
                       "\"measured\"; check start_state and settle_revs), or leave those bins out",
                       ss / total});
  return runs;
}

void PhaseReference(const std::vector<BinRef>& bins, const MisfitOptions& o, double noise, double total, MisfitAnalysis* a) {
  bool any_phase = false, any_pp = false;
  for (const MisfitFeatureStats& f : a->features) {
    if (IsPkPk(f.feature)) {
      any_pp = true;
      if (f.rms > noise) return;  // pk-pk misfits too: not a phase-reference problem alone
    }
    any_phase = any_phase || IsPhase(f.feature);
  }
  if (!any_phase || !any_pp) return;
  double ss = 0, diff_sum = 0, lo = 1e300, hi = -1e300;
  int n = 0, bins_with = 0, bins_large = 0, n_diff = 0;
  for (const BinRef& b : bins) {
    bool has = false, large = false;
    for (std::size_t i = 0; i < b.sweep->features.size(); ++i) {
      const double r = b.bin->residual[i];
      if (!IsPhase(b.sweep->features[i]) || !std::isfinite(r)) continue;
      has = true;
      large = large || std::abs(r) > noise;
      ss += r * r, ++n;
      double d = b.bin->model[i] - b.bin->measured[i];
      if (std::isfinite(d)) diff_sum += d - 360.0 * std::round(d / 360.0), ++n_diff;
    }
    bins_with += has, bins_large += large;
    if (has) lo = std::min(lo, b.bin->speed_rpm), hi = std::max(hi, b.bin->speed_rpm);
  }
  const double rms = n ? std::sqrt(ss / n) : 0.0;
  if (!(rms > noise) || bins_with == 0 || bins_large < o.phase_bin_share * bins_with ||
      ss / total < o.min_share) return;
  std::string pp;
  for (const MisfitFeatureStats& f : a->features)
    if (IsPkPk(f.feature)) pp += std::string(pp.empty() ? "" : ", ") + f.feature + " " + Sig(f.rms);
  a->causes.push_back(
      {"phase_reference",
       "phase reference: the 1X phases misfit at all speeds while pk-pk fits — keyphasor timing "
       "or the phase convention differs between record and model",
       "phase residuals above " + Sig(noise) + " σ in " + std::to_string(bins_large) + " of " +
           std::to_string(bins_with) + " bins (" + Sig(lo, 4) + "–" + Sig(hi, 4) +
           " rpm), phase rms " + Sig(rms) + " σ, mean model − measured " +
           (n_diff ? Sig(diff_sum / n_diff) : std::string("?")) + " deg; pk-pk rms " + pp + " σ",
       "check the keyphasor mark's angle and the phase-lag convention of the import (a constant "
       "offset points at the mark); free beta if it is fixed",
       ss / total});
}

// A set of bins holds the misfit broadly: most of its bins misfit (not one spike among them).
void Concentration(const std::vector<BinRef>& bins, const char* id, const std::string& cause,
                   const std::string& in_name, const std::string& out_name,
                   const std::string& suggestion, const std::function<bool(const BinRef&)>& in,
                   const MisfitOptions& o, double noise, double total, MisfitAnalysis* a) {
  const Split s = SplitBins(bins, in);
  if (!Holds(s, o, noise, total)) return;
  int large = 0;
  for (const BinRef& b : bins) large += b.n > 0 && in(b) && std::sqrt(b.ss / b.n) > noise;
  if (large < o.broad_share * s.bins_in) return;
  a->causes.push_back({id, cause,
                       SplitBasis(s, in_name, out_name, total) + "; " + std::to_string(large) + " of the " +
                           std::to_string(s.bins_in) + " above " + Sig(noise),
                       suggestion, s.ss_in / total});
}

void IsolatedBins(std::vector<BinRef> bins, const MisfitOptions& o, double noise, double total,
                  MisfitAnalysis* a) {
  std::vector<BinRef> isolated;
  for (std::size_t i = 0; i < bins.size(); ++i) {
    const BinRef& b = bins[i];
    if (b.n == 0 || !(std::sqrt(b.ss / b.n) > noise)) continue;
    bool alone = true;
    for (int d : {-1, 1}) {
      const long j = static_cast<long>(i) + d;
      if (j < 0 || j >= static_cast<long>(bins.size()) || bins[j].sweep != b.sweep ||
          std::abs(bins[j].position - b.position) != 1) continue;
      if (b.ss < o.isolated_neighbour_ratio * bins[j].ss) alone = false;
    }
    if (alone) isolated.push_back(b);
  }
  std::sort(isolated.begin(), isolated.end(), [](const BinRef& x, const BinRef& y) { return x.ss > y.ss; });
  const std::size_t allowed = std::max<std::size_t>(1, static_cast<std::size_t>(
                                                           o.isolated_max_share_of_bins * bins.size()));
  if (isolated.size() > allowed) isolated.resize(allowed);
  double ss = 0;
  int n = 0;
  std::string list;
  for (const BinRef& b : isolated) {
    ss += b.ss, n += b.n;
    list += std::string(list.empty() ? "" : ", ") + b.sweep->name + " bin " +
            std::to_string(b.bin->bin) + " (" + Sig(b.bin->speed_rpm, 4) + " rpm, " +
            Pct(b.ss / total) + ")";
  }
  if (isolated.empty() || ss / total < std::max(o.isolated_share, o.min_share)) return;
  const double rest = a->n_residuals > n ? std::sqrt((total - ss) / (a->n_residuals - n)) : 0.0;
  a->causes.push_back(
      {"isolated_bins",
       "a few isolated bins dominate: non-stationary bins (transients, spikes) that a steady "
       "replay does not reproduce",
       std::to_string(isolated.size()) + " bin(s), each with ≥ " + Sig(o.isolated_neighbour_ratio) +
           "× the Σr² of its neighbours, hold " + Pct(ss / total) + " of the fitted Σr²: " + list +
           "; without them the weighted rms is " + Sig(rest),
       "look at those bins in the record; exclude them from the fit if they are transients or "
       "spikes",
       ss / total});
}

void Diagnose(const MisfitInput& in, const std::vector<const MisfitSweepInput*>& fitted,
              const MisfitOptions& o, double noise, double total, MisfitAnalysis* a) {
  std::vector<BinRef> bins;
  for (const MisfitSweepInput* sw : fitted) {
    for (std::size_t p = 0; p < sw->bins.size(); ++p) {
      BinRef b{sw, &sw->bins[p], static_cast<int>(p)};
      for (double r : sw->bins[p].residual)
        if (std::isfinite(r)) b.ss += r * r, ++b.n;
      bins.push_back(b);
    }
  }
  const std::vector<int> runs = StartState(bins, fitted, o, noise, total, a);
  // Once the start state explains a sweep's leading bins, the other patterns are looked for
  // without them.
  bins.erase(std::remove_if(bins.begin(), bins.end(),
                            [&](const BinRef& b) {
                              const auto k = std::find(fitted.begin(), fitted.end(), b.sweep) - fitted.begin();
                              return b.position < runs[k];
                            }),
             bins.end());
  PhaseReference(bins, o, noise, total, a);
  Concentration(bins, "contact_law",
                "contact: the misfit is confined to the rubbing bins — the contact law is missing "
                "or wrong for this record",
                "the rubbing bins", "the bins that do not rub",
                "try the other contact laws (--laws piecewise,rebound,hunt-crossley), free Kc and "
                "mu, and check the clearance d",
                [](const BinRef& b) { return b.bin->rubbing; }, o, noise, total, a);
  if (in.critical_rpm) {
    const double c = *in.critical_rpm;
    Concentration(bins, "below_critical",
                  "linear rotor: the misfit sits below the critical speed (" + Sig(c, 4) +
                      " rpm) in bins that do not rub — bearing clearance, a static load or the "
                      "rig's m, c, k",
                  "the non-rubbing bins below " + Sig(c, 4) + " rpm", "the other bins",
                  "free db; check the rig's m, c, k in the store and the mean position (static "
                  "load, gravity, misalignment)",
                  [c](const BinRef& b) { return !b.bin->rubbing && b.bin->speed_rpm < c; }, o,
                  noise, total, a);
    const double band = o.near_critical_band * c;
    Concentration(bins, "near_critical",
                  "resonance: the misfit sits near the critical speed (" + Sig(c, 4) + " rpm ± " +
                      Sig(100 * o.near_critical_band, 2) + " %) — the model's resonance (its speed, "
                      "height or the jump out of it) is not the record's",
                  "the bins within " + Sig(band, 3) + " rpm of " + Sig(c, 4) + " rpm", "the other bins",
                  "check e, the bearing clearance db and the rig's m, c, k; a fit that stopped in a "
                  "local minimum shows this too: more starts (--starts, screen_points)",
                  [c, band](const BinRef& b) { return std::abs(b.bin->speed_rpm - c) <= band; }, o,
                  noise, total, a);
  }
  IsolatedBins(bins, o, noise, total, a);
}

}  // namespace

bool AnalyseMisfit(const MisfitInput& in, const MisfitOptions& o, double within_noise_rms,
                   MisfitAnalysis* out, std::string* why) {
  if (!o.IsValid(why)) return false;
  MisfitAnalysis a;
  a.law = in.law;
  std::vector<const MisfitSweepInput*> fitted;
  double total = 0;
  std::vector<MisfitFeatureStats> features;
  std::vector<double> feature_ss;
  for (const MisfitSweepInput& sw : in.sweeps) {
    MisfitSweepStats st{sw.name, sw.heldout};
    double ss = 0;
    for (const MisfitBin& b : sw.bins) {
      if (b.residual.size() != sw.features.size()) {
        if (why) *why = in.law + ": sweep " + sw.name + " bin " + std::to_string(b.bin) +
                        ": residuals do not match the features";
        return false;
      }
      for (std::size_t i = 0; i < sw.features.size(); ++i) {
        const double r = b.residual[i];
        if (!std::isfinite(r)) continue;
        ss += r * r, ++st.n_residuals;
        if (sw.heldout) continue;
        auto f = std::find_if(features.begin(), features.end(),
                              [&](const MisfitFeatureStats& x) { return x.feature == sw.features[i]; });
        if (f == features.end()) {
          features.push_back({sw.features[i]});
          feature_ss.push_back(0);
          f = features.end() - 1;
        }
        feature_ss[f - features.begin()] += r * r;
        ++f->n_residuals;
        a.worst.push_back({sw.name, b.bin, b.speed_rpm, sw.features[i], r, b.measured[i],
                           b.model[i], b.rubbing});
      }
    }
    st.rms = st.n_residuals ? std::sqrt(ss / st.n_residuals) : 0.0;
    a.sweeps.push_back(st);
    if (sw.heldout) continue;
    fitted.push_back(&sw);
    total += ss, a.n_residuals += st.n_residuals;
  }
  for (std::size_t i = 0; i < features.size(); ++i)
    features[i].rms = std::sqrt(feature_ss[i] / std::max(1, features[i].n_residuals));
  a.features = std::move(features);
  a.rms = a.n_residuals ? std::sqrt(total / a.n_residuals) : 0.0;
  a.within_noise = a.rms <= within_noise_rms;
  std::stable_sort(a.worst.begin(), a.worst.end(), [](const MisfitWorstBin& x, const MisfitWorstBin& y) {
    return std::abs(x.residual) > std::abs(y.residual);
  });
  if (a.worst.size() > static_cast<std::size_t>(o.worst_bins)) a.worst.resize(o.worst_bins);
  for (MisfitWorstBin& w : a.worst) {
    if (IsPhase(w.feature) && std::isfinite(w.model) && std::isfinite(w.measured))
      w.model -= 360.0 * std::round((w.model - w.measured) / 360.0);
  }
  if (!a.within_noise && total > 0) Diagnose(in, fitted, o, within_noise_rms, total, &a);
  *out = std::move(a);
  return true;
}

// User units of a column: "pp_x_um" -> "um".
std::string ColumnUnit(const std::string& c) {
  const auto us = c.rfind('_');
  return us == std::string::npos ? "" : c.substr(us + 1);
}

std::string MisfitSummary(const MisfitAnalysis& a, const std::string& prefix) {
  std::string out = prefix + "misfit of " + a.law + " (weighted rms " + Sig(a.rms) + "), by sweep:";
  for (const MisfitSweepStats& s : a.sweeps)
    out += " " + s.sweep + (s.heldout ? " (held out)" : "") + " " + Sig(s.rms);
  out += "; by feature:";
  for (const MisfitFeatureStats& f : a.features) out += " " + f.feature + " " + Sig(f.rms);
  out += "\n";
  for (const MisfitWorstBin& w : a.worst) {
    const std::string u = ColumnUnit(w.feature);
    out += prefix + "  worst: " + w.sweep + " bin " + std::to_string(w.bin) + " (" +
           Sig(w.speed_rpm, 4) + " rpm" + (w.rubbing ? ", rubbing" : "") + ") " + w.feature + " " +
           (w.residual > 0 ? "+" : "") + Sig(w.residual) + " σ: measured " + Sig(w.measured, 4) +
           " " + u + ", model " + Sig(w.model, 4) + " " + u + "\n";
  }
  for (const MisfitDiagnosis& d : a.causes) {
    out += prefix + "likely cause: " + d.cause + "\n" + prefix + "  basis: " + d.basis + "\n" +
           prefix + "  try: " + d.suggestion + "\n";
  }
  if (!a.within_noise && a.causes.empty()) {
    out += prefix + "no diagnosed pattern: the misfit is spread over sweeps, bins and features\n";
  }
  return out;
}

}  // namespace rubid
