#include "misfit_json.h"
#include "rubid/rank/result_file.h"

#include <cmath>
#include <limits>
#include <map>

namespace rubid::rank_internal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

// Entry b of a column; NaN where there is none.
double At(const std::vector<double>* column, std::size_t b) {
  return column && b < column->size() ? (*column)[b] : kNaN;
}

std::size_t Length(const std::vector<double>* column) { return column ? column->size() : 0; }

bool IsPhase(const std::string& column) { return column.rfind("phase", 0) == 0; }

// A feature's sigma and weight from the settings, when sigma is a number (um or deg) rather
// than "auto" (then the per-bin sigma is not in the file).
struct FeatureSigma {
  std::string column;
  double sigma = 0, weight = 1;
};
std::vector<FeatureSigma> NumericSigmas(const FitResult& result) {
  std::vector<FeatureSigma> out;
  for (const FeatureSettingSummary& s : result.features) {
    if (!s.sigma) continue;
    FeatureSigma f;
    f.column = s.name + (IsPhase(s.name) ? "_deg" : "_um");
    f.sigma = std::max(*s.sigma, s.floor);
    f.weight = s.weight;
    if (f.sigma > 0) out.push_back(f);
  }
  return out;
}

std::optional<double> CriticalRpm(const LawSummary& law, const FitResult& result) {
  double m = kNaN, k = kNaN;
  if (const ReportedParameter* p = law.Find("m")) m = p->value;
  if (const ReportedParameter* p = law.Find("k")) k = p->value;
  if (!(m > 0 && k > 0) && !result.sweeps.empty()) {
    m = result.sweeps.front().rig_m_kg.value_or(kNaN);
    k = result.sweeps.front().rig_k_N_per_m.value_or(kNaN);
  }
  if (!(m > 0 && k > 0)) return std::nullopt;
  return std::sqrt(k / m) * 60.0 / (2.0 * kPi);
}

// One sweep of one law: residuals from the file, else measured against the curve.
bool ReadSweep(const SweepMisfit& ms, const SweepSummary& sweep, const SpeedCurve* curve,
               const std::vector<FeatureSigma>& sigmas, MisfitSweepInput* out) {
  const NamedColumns& measured = sweep.measured.columns;
  const NamedColumns* res = ms.residuals ? &*ms.residuals : nullptr;
  auto curve_column = [&](const std::string& c) { return curve ? FindColumn(curve->columns, c) : nullptr; };
  std::vector<double> scale;
  std::size_t n = Length(FindColumn(measured, "speed_rpm"));
  if (res) {
    for (const auto& [column, values] : *res) {
      out->features.push_back(column);
      n = std::max(n, values.size());
    }
  } else {
    for (const FeatureSigma& f : sigmas) {
      if (!Length(FindColumn(measured, f.column)) || !Length(curve_column(f.column))) continue;
      out->features.push_back(f.column);
      scale.push_back(std::sqrt(f.weight) / f.sigma);
    }
  }
  if (out->features.empty()) return false;
  const double d_um = sweep.clearance_m * 1e6;
  const double tol = std::max(3e6 * sweep.noise_m.value_or(0.0), 0.02 * d_um);
  const auto* speed = FindColumn(measured, "speed_rpm");
  const auto *mean_y = FindColumn(measured, "mean_y_um"), *pp_y = FindColumn(measured, "pp_y_um");
  const auto *c_speed = curve_column("speed_rpm"), *c_mean_y = curve_column("mean_y_um"),
             *c_pp_y = curve_column("pp_y_um");
  for (std::size_t b = 0; b < n; ++b) {
    MisfitBin bin;
    bin.bin = static_cast<int>(b);
    bin.speed_rpm = At(speed, b);
    if (!std::isfinite(bin.speed_rpm)) bin.speed_rpm = At(c_speed, b);
    bin.rubbing = RubbingBin(At(mean_y, b), At(pp_y, b), d_um, tol) ||
                  RubbingBin(At(c_mean_y, b), At(c_pp_y, b), d_um, tol);
    for (std::size_t i = 0; i < out->features.size(); ++i) {
      const std::string& c = out->features[i];
      bin.measured.push_back(At(FindColumn(measured, c), b));
      bin.model.push_back(At(curve_column(c), b));
      if (res) {
        bin.residual.push_back(At(FindColumn(*res, c), b));
      } else {
        double d = bin.model.back() - bin.measured.back();
        if (IsPhase(c)) d -= 360.0 * std::round(d / 360.0);  // the short way round, as the fit
        bin.residual.push_back(d * scale[i]);
      }
    }
    out->bins.push_back(std::move(bin));
  }
  return true;
}

bool ReadLaw(const FitResult& result, const LawSummary& law, const std::vector<FeatureSigma>& sigmas,
             MisfitInput* in) {
  if (!law.Exclusion().empty()) return false;  // not ranked: its misfit means nothing
  in->law = law.law;
  in->critical_rpm = CriticalRpm(law, result);
  for (const SweepMisfit& ms : law.sweep_misfits) {
    const SweepSummary* sweep = result.FindSweep(ms.sweep);
    if (!sweep) continue;
    MisfitSweepInput s;
    s.name = ms.sweep;
    s.heldout = ms.heldout;
    s.clearance_m = sweep->clearance_m;
    if (ReadSweep(ms, *sweep, law.CurveFor(ms.sweep), sigmas, &s)) in->sweeps.push_back(std::move(s));
  }
  return !in->sweeps.empty();
}

json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

std::vector<MisfitInput> MisfitInputs(const FitResult& result) {
  std::vector<MisfitInput> inputs;
  const std::vector<FeatureSigma> sigmas = NumericSigmas(result);
  for (const LawSummary& law : result.laws) {
    MisfitInput in;
    if (ReadLaw(result, law, sigmas, &in)) inputs.push_back(std::move(in));
  }
  return inputs;
}

json MisfitJson(const MisfitAnalysis& a) {
  json j;
  j["law"] = a.law;
  j["rms"] = NumberOrNull(a.rms);
  j["n_residuals"] = a.n_residuals;
  j["within_noise"] = a.within_noise;
  json sweeps = json::array(), features = json::array(), worst = json::array(), causes = json::array();
  for (const MisfitSweepStats& s : a.sweeps) {
    sweeps.push_back({{"name", s.sweep}, {"heldout", s.heldout}, {"rms", NumberOrNull(s.rms)},
                      {"n_residuals", s.n_residuals}});
  }
  for (const MisfitFeatureStats& f : a.features) {
    features.push_back({{"feature", f.feature}, {"rms", NumberOrNull(f.rms)}, {"n_residuals", f.n_residuals}});
  }
  for (const MisfitWorstBin& w : a.worst) {
    worst.push_back({{"sweep", w.sweep}, {"bin", w.bin}, {"speed_rpm", NumberOrNull(w.speed_rpm)},
                     {"feature", w.feature}, {"residual", NumberOrNull(w.residual)},
                     {"measured", NumberOrNull(w.measured)}, {"model", NumberOrNull(w.model)},
                     {"rubbing", w.rubbing}});
  }
  for (const MisfitDiagnosis& d : a.causes) {
    causes.push_back({{"id", d.id}, {"cause", d.cause}, {"basis", d.basis},
                      {"suggestion", d.suggestion}, {"share", NumberOrNull(d.share)}});
  }
  j["sweeps"] = sweeps;
  j["features"] = features;
  j["worst_bins"] = worst;
  j["causes"] = causes;
  return j;
}

}  // namespace rubid::rank_internal

namespace rubid {

bool MisfitFromResultJson(const std::string& json_text, const std::string& source,
                          const MisfitOptions& options, double within_noise_rms,
                          std::vector<MisfitAnalysis>* analyses, std::string* error) {
  FitResult result;
  return ParseFitResult(json_text, source, &result, error) &&
         MisfitFromResult(result, options, within_noise_rms, analyses, error);
}

}  // namespace rubid
