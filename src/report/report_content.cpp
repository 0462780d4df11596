#include "report_content.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "rubid/model/model.h"
#include "rubid/report/user_units.h"
#include "rubid/version.h"

namespace rubid::report_internal {
namespace {

std::string Sig(double v, int digits = 3) { return FormatSignificant(v, digits); }

std::string OptSig(const std::optional<double>& v) { return v ? Sig(*v) : "—"; }

Block Paragraph(const std::string& t, Block::Kind kind = Block::kParagraph) {
  Block b;
  b.kind = kind;
  b.text = t;
  return b;
}

Block TableBlock(Table t) {
  Block b;
  b.kind = Block::kTable;
  b.table = std::move(t);
  return b;
}

// "pp_x_um" -> "pp_x (µm)", "phase_1x_y_deg" -> "phase_1x_y (deg)".
std::string ColumnLabel(const std::string& c) {
  const auto us = c.rfind('_');
  if (us == std::string::npos) return c;
  const std::string unit = c.substr(us + 1), stem = c.substr(0, us);
  if (unit == "um") return stem + " (µm)";
  if (unit == "deg") return stem + " (deg)";
  if (unit == "rpm") return stem + " (rpm)";
  return c;
}

// The ranked laws in rank order, then those that were not ranked, in file order.
std::vector<const LawSummary*> LawsInRankOrder(const FitSummary& r, const Ranking& ranking) {
  std::vector<const LawSummary*> order;
  for (const RankEntry& e : ranking.entries)
    if (const LawSummary* l = r.Find(e.law)) order.push_back(l);
  for (const LawSummary& l : r.laws) {
    const bool ranked = std::any_of(ranking.entries.begin(), ranking.entries.end(),
                                    [&](const RankEntry& e) { return e.law == l.law; });
    if (!ranked) order.push_back(&l);
  }
  return order;
}

// Bins the fit down-weighted (not stationary) or left out, with the reasons.
void AddBinSelection(const FitSummary& r, Section* s) {
  Table t;
  t.header = {"sweep", "speed (rpm)", "what the fit did", "why"};
  t.numeric = {false, true, false, false};
  for (const SweepSummary& sw : r.sweeps) {
    for (const auto& n : sw.left_out_bins) t.rows.push_back({sw.name, Sig(n.speed_rpm, 4), "left out", n.reason});
    for (const auto& n : sw.flagged_bins) t.rows.push_back({sw.name, Sig(n.speed_rpm, 4), n.action, n.reason});
  }
  if (t.rows.empty()) {
    s->blocks.push_back(Paragraph("Every speed bin was fitted at its own sigmas: none was flagged as "
                                  "not stationary, none left out (docs/fit-config.md, [bins])."));
    return;
  }
  t.flagged_rows.assign(t.rows.size(), false);
  s->blocks.push_back(Paragraph(std::to_string(t.rows.size()) +
                                " bin(s) not fitted as the others: left out (speed_range, exclude, or not "
                                "stationary with non_stationary = \"exclude\"), or down-weighted as not "
                                "stationary (their sigmas multiplied; docs/fit-config.md, [bins])."));
  s->blocks.push_back(TableBlock(std::move(t)));
}

Section DataSection(const FitSummary& r) {
  Section s{"Data", {}};
  if (r.sweeps.empty()) {
    s.blocks.push_back(Paragraph("result.json lists no sweeps."));
    return s;
  }
  int synthetic = 0, heldout = 0;
  Table t;
  t.header = {"sweep", "origin", "role", "clearance (mm)", "direction", "speed range (rpm)",
              "speed bins", "probe noise (µm rms)", "file"};
  t.numeric = {false, false, false, true, false, true, true, true, false};
  for (const SweepSummary& sw : r.sweeps) {
    synthetic += sw.synthetic;
    heldout += sw.heldout;
    t.rows.push_back({sw.name, sw.synthetic ? "SYNTHETIC" : "measured",
                      sw.heldout ? "held out (scored, not fitted)" : "fitted",
                      Sig(sw.clearance_m * 1e3), sw.direction,
                      Sig(sw.speed_min_rpm, 4) + " – " + Sig(sw.speed_max_rpm, 4),
                      std::to_string(sw.n_bins),
                      sw.noise_m ? Sig(*sw.noise_m * 1e6) : "—", sw.file.empty() ? "—" : sw.file});
    t.flagged_rows.push_back(sw.synthetic);
  }
  s.blocks.push_back(Paragraph(std::to_string(r.sweeps.size()) + " sweep(s): " +
                               std::to_string(r.sweeps.size() - heldout) + " fitted, " +
                               std::to_string(heldout) + " held out; " + std::to_string(synthetic) +
                               " synthetic."));
  s.blocks.push_back(TableBlock(std::move(t)));
  AddBinSelection(r, &s);
  return s;
}

// The likelihood-ratio test of a nested first pair (Ranking::nested), which names the answer.
Block NestedTestBlock(const NestedTest& t, const Ranking& ranking) {
  const std::string& first = ranking.entries.front().law;
  const bool one = t.degrees == 1;
  std::string text = "Nested laws: " + t.wider + " " + std::string(NestingStatement(t.wider, t.narrower)) +
                     " is " + t.narrower + ", so " + t.wider + " fits at least as well with " +
                     (one ? "one free parameter" : "two free parameters") + " more. "
                     "Likelihood ratio (−2 log L of " + t.narrower + " minus that of " + t.wider +
                     ", over max(1, rms²) of " + t.wider + ") " + Sig(t.likelihood_ratio) + ", " +
                     (t.wider_needed ? "not below " : "below ") + Sig(t.limit) +
                     (one ? " (χ² with one degree of freedom at 95 %): " : " (χ² with two degrees of freedom at 95 %): ");
  text += t.wider_needed ? t.symbol + " is needed, and " + t.wider + " is the answer"
                         : t.symbol + " is not needed, and " + t.narrower + " is the answer";
  if (first != t.Preferred()) text += " although " + first + " ranks first by " + std::string(CriterionName(ranking.criterion));
  return Paragraph(text + ".");
}

Section RankingSection(const FitSummary& r, const Ranking& ranking) {
  Section s{"Ranking of the contact laws", {}};
  s.blocks.push_back(Paragraph("Verdict: " + ranking.verdict, Block::kStrong));
  Table t;
  t.header = {"rank", "law", "rms", "held-out rms", "AIC", "ΔAIC", "AICc", "BIC", "ΔBIC",
              "Akaike weight", "k (free)", "n (residuals)", "converged"};
  t.numeric = {true, false, true, true, true, true, true, true, true, true, true, true, false};
  for (const RankEntry& e : ranking.entries) {
    // The verdict's law, where the nested test names another than the first (Ranking::best).
    const bool answer = e.law == ranking.best && e.rank != 1;
    t.rows.push_back({std::to_string(e.rank), answer ? e.law + " (answer)" : e.law, Sig(e.rms), OptSig(e.heldout_rms),
                      Sig(e.aic, 4), Sig(e.delta_aic), Sig(e.aicc, 4), Sig(e.bic, 4),
                      Sig(e.delta_bic), e.akaike_weight < 1e-3 ? "< 0.001" : Sig(e.akaike_weight), std::to_string(e.n_parameters),
                      std::to_string(e.n_residuals), e.converged ? "yes" : "NO"});
    t.flagged_rows.push_back(!e.converged);
  }
  s.blocks.push_back(TableBlock(std::move(t)));
  if (ranking.nested) s.blocks.push_back(NestedTestBlock(*ranking.nested, ranking));
  if (ranking.RelativeOnly()) {
    s.blocks.push_back(Paragraph(
        "Relative only: no law explains the data to within the noise (the best weighted rms, " +
            Sig(ranking.entries[0].rms) + ", is above " + Sig(ranking.within_noise_rms) +
            "). The order says which law misfits less, not which is right, and the evidence "
            "scale below does not apply. Where the misfit sits: the next section.",
        Block::kWarning));
  }
  std::string not_ranked;
  for (const LawSummary& l : r.laws) {
    const std::string bad = l.FailedSweep();
    if (!l.fitted) not_ranked += "; " + l.law + ": every start failed";
    else if (!bad.empty()) not_ranked += "; " + l.law + ": the replay at the best parameters failed on " + bad;
  }
  if (!not_ranked.empty()) {
    s.blocks.push_back(Paragraph("Not ranked" + not_ranked + ".", Block::kWarning));
  }
  // Where the misfit lives: per law and sweep, weighted and per feature in user units.
  std::vector<std::string> columns;
  for (const LawSummary& l : r.laws)
    for (const SweepMisfit& m : l.sweep_misfits)
      for (const auto& [name, v] : m.feature_rms)
        if (std::find(columns.begin(), columns.end(), name) == columns.end()) columns.push_back(name);
  Table misfit;
  misfit.header = {"law", "sweep", "role", "rms (weighted)"};
  for (const std::string& c : columns) misfit.header.push_back(ColumnLabel(c) + " rms");
  misfit.numeric.assign(misfit.header.size(), true);
  misfit.numeric[0] = misfit.numeric[1] = misfit.numeric[2] = false;
  for (const LawSummary* l : LawsInRankOrder(r, ranking)) {
    for (const SweepMisfit& m : l->sweep_misfits) {
      std::vector<std::string> row{l->law, m.sweep, m.heldout ? "held out" : "fitted",
                                   m.ok ? OptSig(m.rms) : "failed: " + m.message};
      for (const std::string& c : columns) {
        std::string cell = "—";
        for (const auto& [name, v] : m.feature_rms)
          if (name == c) cell = Sig(v);
        row.push_back(cell);
      }
      misfit.rows.push_back(row);
      misfit.flagged_rows.push_back(!m.ok);
    }
  }
  if (!misfit.rows.empty()) {
    s.blocks.push_back(Paragraph("Misfit by sweep", Block::kHeading));
    s.blocks.push_back(Paragraph("The weighted rms per sweep, and the unweighted rms misfit of "
                                 "each feature in its own unit."));
    s.blocks.push_back(TableBlock(std::move(misfit)));
  }
  std::string loss;
  for (const auto& [k, v] : r.settings)
    if (k == "loss") loss = v;
  if (!loss.empty() && loss != "trivial") {
    s.blocks.push_back(Paragraph(
        "The fit used a " + loss + " loss: its cost, 0.5 Σρ(r²), is not 0.5 Σr². The criteria "
        "use Σr² = n·rms², the Gaussian likelihood of the weighted residuals; as the parameters "
        "minimise the robust cost instead, AIC and BIC are approximate here."));
  }
  s.blocks.push_back(Paragraph(
      "Ranked by " + std::string(CriterionName(ranking.criterion)) +
      (ranking.criterion == RankCriterion::kRms ? " (the paper's criterion)" : "") +
      ". rms is the weighted rms residual, each residual divided by its noise σ: about 1 means the "
      "law fits to within the noise. With Σr² = n·rms² (2·cost for the trivial loss), k free "
      "parameters and n residuals: "
      "AIC = Σr² + 2k, AICc = AIC + 2k(k+1)/(n−k−1), BIC = Σr² + k ln n (least squares with "
      "known σ). A difference below 2 is inconclusive, 2–6 positive, 6–10 strong, above 10 "
      "decisive. The Akaike weight is exp(−ΔAIC/2) normalised over the laws."));
  return s;
}

// A residual in sigma with its sign ("+412", "-3.10").
std::string Signed(double v) { return (v > 0 ? "+" : "") + Sig(v); }

// Where the best law's misfit sits: by sweep, by feature, the worst bins, the likely causes.
Section MisfitSection(const Ranking& ranking) {
  Section s{"Where the misfit sits", {}};
  if (ranking.misfit.empty()) {
    s.blocks.push_back(Paragraph("result.json carries no per-bin residuals of the best law."));
    return s;
  }
  const MisfitAnalysis& a = *ranking.BestMisfit();
  const std::string noise = Sig(ranking.within_noise_rms);
  s.blocks.push_back(Paragraph(
      a.within_noise
          ? a.law + " fits to within the noise (weighted rms " + Sig(a.rms) + " ≤ " + noise +
                "): no cause is looked for."
          : "No law explains the data to within the noise: the best, " + a.law + ", misfits by " +
                Sig(a.rms) + " × the noise (within the noise means a weighted rms ≤ " + noise +
                (ranking.quality == FitQuality::kFarFromNoise
                     ? "; above " + Sig(ranking.far_rms) + " is far from it)."
                     : ")."),
      a.within_noise ? Block::kParagraph : Block::kStrong));
  Table t;
  t.header = {"sweep", "role", "weighted rms", "residuals"};
  t.numeric = {false, false, true, true};
  for (const MisfitSweepStats& w : a.sweeps) {
    t.rows.push_back({w.sweep, w.heldout ? "held out" : "fitted", Sig(w.rms), std::to_string(w.n_residuals)});
    t.flagged_rows.push_back(w.rms > ranking.within_noise_rms);
  }
  s.blocks.push_back(TableBlock(std::move(t)));
  std::string by_feature = "By feature (weighted rms over the fitted sweeps, in σ):";
  for (const MisfitFeatureStats& f : a.features) by_feature += " " + ColumnLabel(f.feature) + " " + Sig(f.rms) + ";";
  by_feature.back() = '.';
  s.blocks.push_back(Paragraph(by_feature));
  if (!a.worst.empty()) {
    Table w;
    w.header = {"sweep", "bin", "speed (rpm)", "feature", "residual (σ)", "measured", "model", "rubbing"};
    w.numeric = {false, true, true, false, true, true, true, false};
    for (const MisfitWorstBin& b : a.worst) {
      w.rows.push_back({b.sweep, std::to_string(b.bin), Sig(b.speed_rpm, 4), ColumnLabel(b.feature),
                        Signed(b.residual), Sig(b.measured, 4), Sig(b.model, 4), b.rubbing ? "yes" : "no"});
    }
    s.blocks.push_back(Paragraph("The worst bins: residual in σ as the fit computes it, (model + noise bias − measured) / σ; "
                                 "measured and model (noise-free) values in the feature's unit.",
                                 Block::kParagraph));
    s.blocks.push_back(TableBlock(std::move(w)));
  }
  if (!a.within_noise) {
    if (a.causes.empty()) {
      s.blocks.push_back(Paragraph("Likely causes: none of the diagnosed patterns holds (docs/ranking.md); "
                                   "the misfit is spread over sweeps, bins and features."));
    } else {
      Table c;
      c.header = {"likely cause", "measured basis", "try"};
      c.numeric = {false, false, false};
      for (const MisfitDiagnosis& d : a.causes) c.rows.push_back({d.cause, d.basis, d.suggestion});
      s.blocks.push_back(Paragraph("Likely causes", Block::kHeading));
      s.blocks.push_back(TableBlock(std::move(c)));
    }
  }
  return s;
}

// The status column already says "fixed": keep only what the reason adds to it
// ("fixed (from the files)" -> "from the files").
std::string FixedNote(const std::string& reason) {
  if (reason == "fixed") return "";
  if (reason.rfind("fixed (", 0) == 0 && reason.back() == ')') return reason.substr(7, reason.size() - 8);
  return reason;
}

double ShaftK(const LawSummary& l) {
  const ReportedParameter* k = l.Find("k");
  return k && k->value > 0 ? k->value : Model().k;
}

// One parameter's row: value, error and interval to the decimal place the error allows; an
// undetermined parameter says so instead of a number; the profile interval where one was computed.
std::vector<std::string> ParameterRow(const ReportedParameter& p, double k, bool any_profile,
                                      bool* undetermined) {
  const UserUnit u = UserUnitFor(p.name, k, p.unit);
  std::string value = FormatUser(u, p.value), se = "—", ci = "—";
  std::string note = p.free ? p.reason : FixedNote(p.reason);
  if (p.std_error) {
    const double e = *p.std_error;
    value = FormatUserAt(u, p.value, e);
    se = "±" + FormatUserAt(u, e, e);
    if (p.ci95) ci = "[" + FormatUserAt(u, p.ci95->first, e) + ", " + FormatUserAt(u, p.ci95->second, e) + "]";
  } else if (p.ci95) {
    ci = "[" + FormatUser(u, p.ci95->first) + ", " + FormatUser(u, p.ci95->second) + "]";
  }
  if (p.ci95 && p.ci95_clipped) ci += " (cut at a bound)";
  *undetermined = p.free && !p.identifiable;
  if (*undetermined) {
    note = (p.reason.empty() ? "the data do not determine it" : p.reason) +
           " (the fit stopped at " + value + "; not an estimate)";
    value = "not determined";
    se = ci = "—";
  }
  if (p.name == "Kc" && u.suffix == "k") {
    const std::string n = "k = " + Sig(k * 1e-3) + " N/mm";
    note = note.empty() ? n : note + "; " + n;
  }
  std::vector<std::string> row{p.name, value, se, ci, u.label, p.free ? "fitted" : "fixed",
                               p.free ? (p.identifiable ? "yes" : "NO") : "—", note};
  if (!any_profile) return row;
  std::string pci = "—";
  if (p.profile && !p.profile->ok) {
    pci = "failed";
  } else if (p.profile) {
    const std::optional<double> e = p.std_error;
    auto end = [&](const std::optional<double>& v) {
      return v ? (e ? FormatUserAt(u, *v, *e) : FormatUser(u, *v)) : std::string("open");
    };
    pci = "[" + end(p.profile->lower) + ", " + end(p.profile->upper) + "]";
  }
  if (p.profile && !p.profile->message.empty()) {
    std::string& n = row.back();
    n += (n.empty() ? "" : "; ") + std::string("profile: ") + p.profile->message;
    if (p.profile->best_value) n += ", lowest at " + FormatUser(u, *p.profile->best_value) +
                                      (u.suffix.empty() && u.label != "-" ? " " + u.label : "");
  }
  row.insert(row.begin() + 4, pci);
  return row;
}

// A law's parameters, fitted first (file order), then the fixed ones; a profile-likelihood
// column only where the fit profiled something (uncertainty.profile).
Table ParameterTable(const LawSummary& l) {
  const double k = ShaftK(l);
  Table t;
  t.header = {"parameter", "value", "± std. error", "95 % interval", "unit", "status",
              "identifiable", "note"};
  t.numeric = {false, true, true, true, false, false, false, false};
  bool any_profile = false;
  for (const ReportedParameter& p : l.parameters) any_profile = any_profile || p.profile.has_value();
  if (any_profile) {
    t.header.insert(t.header.begin() + 4, "profile 95 %");
    t.numeric.insert(t.numeric.begin() + 4, true);
  }
  for (bool free : {true, false}) {
    for (const ReportedParameter& p : l.parameters) {
      if (p.free != free) continue;
      bool undetermined = false;
      t.rows.push_back(ParameterRow(p, k, any_profile, &undetermined));
      t.flagged_rows.push_back(undetermined);
    }
  }
  return t;
}

// Cost, rms, counts and how the starts ended.
std::string FitStats(const LawSummary& l) {
  std::string stats = "cost " + Sig(l.cost, 4) + ", rms " + Sig(l.rms) +
                      (l.heldout_rms ? ", held-out rms " + Sig(*l.heldout_rms) : "") + ", " +
                      std::to_string(l.n_residuals) + " residuals, " +
                      std::to_string(l.n_parameters) + " free parameters";
  if (l.starts.total > 0) {
    const int unconverged = l.starts.total - l.starts.converged - l.starts.failed;
    stats += "; " + std::to_string(l.starts.total) + (l.starts.total == 1 ? " start: " : " starts: ") +
             std::to_string(l.starts.converged) + " converged, " +
             (unconverged ? std::to_string(unconverged) + " stopped unconverged, " : "") +
             std::to_string(l.starts.failed) + " failed";
  }
  return stats + (l.converged ? "." : "; the best start did NOT converge.");
}

// The singular values of the weighted Jacobian and the correlation matrix, with a warning
// where two parameters correlate by more than 0.95.
void ConditioningBlocks(const LawSummary& l, std::vector<Block>* blocks) {
  if (!l.singular_values.empty()) {
    std::string sv = "Singular values of the weighted Jacobian:";
    for (double v : l.singular_values) sv += " " + Sig(v);
    const double ratio = l.singular_values.back() / l.singular_values.front();
    if (l.singular_values.front() > 0) sv += " (smallest/largest " + Sig(ratio) + ")";
    blocks->push_back(Paragraph(sv + "."));
  }
  if (l.correlation.empty()) return;
  Table c;
  c.header.push_back("correlation");
  for (const auto& n : l.correlation_names) c.header.push_back(n);
  c.numeric.assign(c.header.size(), true);
  c.numeric[0] = false;
  bool strong = false;
  for (std::size_t i = 0; i < l.correlation.size(); ++i) {
    std::vector<std::string> row{l.correlation_names[i]};
    for (std::size_t j = 0; j < l.correlation[i].size(); ++j) {
      const double v = l.correlation[i][j];
      char buf[16];
      std::snprintf(buf, sizeof buf, "%+.2f", v);
      row.push_back(std::isfinite(v) ? buf : "—");
      if (i != j && std::abs(v) > 0.95) strong = true;
    }
    c.rows.push_back(row);
  }
  blocks->push_back(TableBlock(std::move(c)));
  if (strong) {
    blocks->push_back(Paragraph("Some parameters correlate by more than 0.95: the data "
                                "constrain their combination better than each one.",
                                Block::kWarning));
  }
}

Section ParameterSection(const FitSummary& r, const Ranking& ranking) {
  Section s{"Parameters", {}};
  s.blocks.push_back(Paragraph(
      "Values in user units: lengths in µm, β in degrees, K_c as a multiple of the shaft "
      "stiffness k. ± is one standard error; the 95 % interval is the fit's (±1.96 standard errors "
      "from the Jacobian); the profile 95 % interval, where the fit computed one, is where twice "
      "the cost, the other parameters refitted, has risen by the threshold (3.84, χ²₁ at 95 %, by "
      "default) times the residual scale "
      "(it follows the cost where it is not quadratic). A parameter the data "
      "cannot determine is shown as not determined, with the reason, instead of a number."));
  for (const LawSummary* l : LawsInRankOrder(r, ranking)) {
    int rank = 0;
    for (const RankEntry& e : ranking.entries)
      if (e.law == l->law) rank = e.rank;
    s.blocks.push_back(Paragraph(l->law + (rank ? " (rank " + std::to_string(rank) + ")"
                                           : l->fitted ? " (not ranked)" : " (not fitted)"),
                                 Block::kHeading));
    Table t = ParameterTable(*l);
    if (t.rows.empty()) s.blocks.push_back(Paragraph("result.json lists no parameters for this law."));
    else s.blocks.push_back(TableBlock(std::move(t)));
    s.blocks.push_back(Paragraph(FitStats(*l)));
    ConditioningBlocks(*l, &s.blocks);
  }
  return s;
}

Section FigureSection(const std::string& title, PlotKind kind, const std::vector<PlotFile>& plots,
                      const std::string& none) {
  Section s{title, {}};
  for (std::size_t i = 0; i < plots.size(); ++i) {
    if (plots[i].kind != kind) continue;
    Block b;
    b.kind = Block::kFigure;
    b.figure = &plots[i];
    b.figure_index = static_cast<int>(i) + 1;
    s.blocks.push_back(b);
  }
  if (s.blocks.empty()) s.blocks.push_back(Paragraph(none));
  return s;
}

Section SettingsSection(const FitSummary& r) {
  Section s{"Fit settings", {}};
  if (r.settings.empty()) {
    s.blocks.push_back(Paragraph("result.json records no settings."));
    return s;
  }
  Table t;
  t.header = {"setting", "value"};
  t.numeric = {false, false};
  for (const auto& [k, v] : r.settings) t.rows.push_back({k, v});
  s.blocks.push_back(TableBlock(std::move(t)));
  return s;
}

Section ProvenanceSection(const FitSummary& r) {
  Section s{"Provenance", {}};
  Table t;
  t.header = {"", ""};
  t.numeric = {false, false};
  const std::string file = std::filesystem::path(r.source).filename().string();
  t.rows.push_back({"fit made by", "rubid " + r.rubid_version});
  t.rows.push_back({"report made by", std::string("rubid ") + RUBID_VERSION});
  t.rows.push_back({"result file", file});
  t.rows.push_back({"rebuild", "rubid report DIR/" + file + " (no refit)"});
  t.rows.push_back({"figures", "gnuplot, SVG terminal"});
  s.blocks.push_back(TableBlock(std::move(t)));
  return s;
}

}  // namespace

Document BuildDocument(const FitSummary& r, const Ranking& ranking, const std::vector<PlotFile>& plots) {
  Document doc;
  doc.title = "rubid fit report";
  if (r.AnySynthetic()) {
    int n = 0;
    for (const auto& s : r.sweeps) n += s.synthetic;
    doc.preamble.push_back(Paragraph(
        "SYNTHETIC DATA: " + std::to_string(n) + " of " + std::to_string(r.sweeps.size()) +
            " sweeps were made by rubid's simulator, not recorded on a rig. The ranking and the "
            "parameters below describe simulated data, not the RK-4.",
        Block::kWarning));
  }
  doc.preamble.push_back(Paragraph(ranking.verdict, Block::kStrong));
  doc.sections.push_back(DataSection(r));
  doc.sections.push_back(RankingSection(r, ranking));
  doc.sections.push_back(MisfitSection(ranking));
  doc.sections.push_back(ParameterSection(r, ranking));
  doc.sections.push_back(FigureSection("pk-pk against speed", PlotKind::kPkPk, plots,
                                       "result.json carries no measured or fitted curves."));
  doc.sections.push_back(FigureSection("Residuals against speed", PlotKind::kResiduals, plots,
                                       "result.json carries no curves to take residuals of."));
  doc.sections.push_back(FigureSection("Orbits", PlotKind::kOrbit, plots,
                                       "result.json carries no orbit samples."));
  const std::string no_h5 = "No fit.h5 with the measured and fitted 1X curves beside result.json.";
  doc.sections.push_back(FigureSection("Bode plots (1X amplitude and phase lag)", PlotKind::kBode, plots, no_h5));
  doc.sections.push_back(FigureSection("Polar plots (1X vector)", PlotKind::kPolar, plots, no_h5));
  doc.sections.push_back(FigureSection("Full-spectrum cascades", PlotKind::kCascade, plots, no_h5));
  doc.sections.push_back(FigureSection("Shaft centreline", PlotKind::kCentreline, plots, no_h5));
  doc.sections.push_back(FigureSection(
      "Bifurcation diagram (best law)", PlotKind::kBifurcation, plots,
      "No bifurcation diagram: no law is ranked, or the report was made without it."));
  doc.sections.push_back(SettingsSection(r));
  doc.sections.push_back(ProvenanceSection(r));
  return doc;
}

}  // namespace rubid::report_internal
