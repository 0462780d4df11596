#include "rubid/fit/problem.h"
#include "rubid/util/format.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "rubid/util/units.h"

namespace rubid {

namespace {

struct FeatureInfo {
  FeatureId id;
  const char* name;
  bool phase;
};
constexpr FeatureInfo kFeatures[] = {
    {FeatureId::kPpX, "pp_x", false},           {FeatureId::kPpY, "pp_y", false},
    {FeatureId::kMeanX, "mean_x", false},       {FeatureId::kMeanY, "mean_y", false},
    {FeatureId::kAmp1xX, "amp_1x_x", false},    {FeatureId::kAmp1xY, "amp_1x_y", false},
    {FeatureId::kPhase1xX, "phase_1x_x", true}, {FeatureId::kPhase1xY, "phase_1x_y", true},
    {FeatureId::kAmp2xX, "amp_2x_x", false},    {FeatureId::kAmp2xY, "amp_2x_y", false},
    {FeatureId::kAmpHalfX, "amp_half_x", false}, {FeatureId::kAmpHalfY, "amp_half_y", false},
};

const FeatureInfo& Info(FeatureId id) {
  for (const FeatureInfo& f : kFeatures) {
    if (f.id == id) return f;
  }
  return kFeatures[0];
}

// The value of a parameter the files set, in a sweep (nullopt for the others).
std::optional<double> FileValue(const std::string& name, const FitSweep& s) {
  if (name == "m") return s.rig_m_kg;
  if (name == "c") return s.rig_c_kg_per_s;
  if (name == "k") return s.rig_k_N_per_m;
  if (name == "d") return s.clearance_m;
  return std::nullopt;
}

}  // namespace

const std::vector<FeatureId>& AllFeatures() {
  static const std::vector<FeatureId> all = [] {
    std::vector<FeatureId> v;
    for (const FeatureInfo& f : kFeatures) v.push_back(f.id);
    return v;
  }();
  return all;
}

bool FindFeature(std::string_view name, FeatureId* id) {
  for (const FeatureInfo& f : kFeatures) {
    if (name == f.name) {
      *id = f.id;
      return true;
    }
  }
  return false;
}

std::string_view FeatureName(FeatureId id) { return Info(id).name; }
std::string FeatureColumn(FeatureId id) {
  return std::string(Info(id).name) + (Info(id).phase ? "_deg" : "_um");
}
bool IsPhase(FeatureId id) { return Info(id).phase; }
double FeatureToUser(FeatureId id, double si) { return IsPhase(id) ? si : si * 1e6; }

Model BaseModel(const FitConfig& config, ContactLaw law, const FitSweep& sweep) {
  Model m;
  m.law = law;
  m.rebound_friction = config.rebound_friction;
  for (const std::string& name : ParameterNames()) {
    double* slot = FindParameter(m, name);
    if (const auto f = FileValue(name, sweep)) *slot = *f;
    const auto it = config.parameters.find(name);
    if (it != config.parameters.end() && it->second.value) *slot = *it->second.value;
  }
  return m;
}

bool FreeParameters(const FitConfig& config, ContactLaw law, const std::vector<FitSweep>& fitted,
                    std::vector<FreeParameter>* free, std::string* why) {
  free->clear();
  if (fitted.empty()) {
    *why = "no sweep to fit";
    return false;
  }
  for (const std::string& name : config.free) {
    if (!LawUsesParameter(config, law, name)) continue;
    const ParameterSetting& s = config.parameters.at(name);
    FreeParameter p;
    p.name = name;
    p.log = ParameterIsLog(name, &p.offset);
    p.lower = s.lower;
    p.upper = s.upper;
    p.periodic = name == "beta" || name == "W_angle";  // angles: a turn on is the same point
    if (s.value) {
      p.start = *s.value;
    } else if (const auto f = FileValue(name, fitted.front())) {
      // One value for all sweeps: the files must agree (d: one clearance for all).
      for (const FitSweep& sw : fitted) {
        if (*FileValue(name, sw) != *f) {
          *why = "free parameter '" + name + "' is one value for all sweeps, but sweep '" +
                 sw.name + "' has " + FormatG(*FileValue(name, sw)) + " and sweep '" +
                 fitted.front().name + "' " + FormatG(*f) + " " + std::string(ParameterUnit(name)) +
                 (name == "d" ? " (fit each clearance separately to free d)" : "");
          return false;
        }
      }
      p.start = *f;
    } else {
      Model def;
      p.start = *FindParameter(def, name);
    }
    if (p.start < p.lower || p.start > p.upper) {
      *why = "parameters." + name + ": start value " + FormatG(p.start) + " " +
             std::string(ParameterUnit(name)) + " (from " +
             (s.value ? "the config" : "the file of sweep '" + fitted.front().name + "'") +
             ") lies outside its bounds [" + FormatG(p.lower) + ", " + FormatG(p.upper) + "]";
      return false;
    }
    free->push_back(p);
  }
  if (free->empty()) {
    *why = "law '" + std::string(LawName(law)) + "' has no free parameter";
    return false;
  }
  return true;
}

int SweepTarget::irregular_bins() const {
  return static_cast<int>(std::count(irregular.begin(), irregular.end(), true));
}

std::vector<int> SweepTarget::ModelErrorBins() const {
  std::vector<int> bins;
  const size_t nf = features.size();
  for (size_t b = 0; nf > 0 && (b + 1) * nf <= sigma_model.size(); ++b) {
    for (size_t i = b * nf; i < (b + 1) * nf; ++i) {
      if (sigma_model[i] > sigma_data[i]) {
        bins.push_back(static_cast<int>(b));
        break;
      }
    }
  }
  return bins;
}

void SweepTarget::SetModelError(const std::vector<double>& model_sigma) {
  for (size_t k = 0; k < scale.size() && k < model_sigma.size(); ++k) {
    const double s = std::hypot(sigma_data[k], model_sigma[k]);
    scale[k] *= sigma[k] / s;  // keeps sqrt(weight)
    sigma[k] = s;
    sigma_model[k] = model_sigma[k];
  }
}

bool MakeSweepTarget(const FitConfig& config, ContactLaw law, const FitSweep& sweep,
                     SweepTarget* t, std::string* why) {
  *t = SweepTarget{};
  t->sweep = &sweep;
  t->base = BaseModel(config, law, sweep);
  t->loss = config.loss;
  t->loss_scale = config.loss_scale;
  // The fixed values must make a valid model; free ones are the solver's business.
  Model check = t->base, defaults;
  for (const std::string& name : config.free) {
    if (LawUsesParameter(config, law, name)) {
      *FindParameter(check, name) = *FindParameter(defaults, name);
    }
  }
  std::string w;
  if (!check.IsValid(&w)) {
    *why = "sweep '" + sweep.name + "': " + w;
    return false;
  }
  std::vector<const FeatureSetting*> settings;
  for (const FeatureSetting& f : config.features) {
    FeatureId id;
    if (!FindFeature(f.name, &id)) {
      *why = "unknown feature '" + f.name + "'";
      return false;
    }
    if (f.sigma_auto && !(sweep.noise_m > 0)) {
      *why = "sweep '" + sweep.name + "'" + (sweep.file.empty() ? "" : " in " + sweep.file) +
             " has no probe-noise estimate, so features." + f.name +
             ".sigma = \"auto\" cannot be used; give sigma (e.g. \"1um\")";
      return false;
    }
    t->features.push_back(id);
    settings.push_back(&f);
  }
  const int spr = sweep.samples_per_rev;
  t->irregular.assign(sweep.bins.size(), false);
  for (size_t b = 0; b < sweep.bins.size(); ++b) {
    if (config.irregular_scatter > 0 && b < sweep.scatter.size() && sweep.scatter[b].revs >= 3 &&
        sweep.noise_m > 0) {
      const double calm = std::sqrt(2.0) * sweep.noise_m;
      t->irregular[b] = std::max(sweep.scatter[b].pp_x, sweep.scatter[b].pp_y) >
                        config.irregular_scatter * calm;
    }
    const Features& m = sweep.measured[b];
    const int nrevs = static_cast<int>(sweep.bins[b].size());
    const int dft_revs = nrevs >= 6 ? nrevs / 6 * 6 : nrevs;
    const double n = static_cast<double>(dft_revs) * spr;  // samples in the DFT
    for (size_t i = 0; i < settings.size(); ++i) {
      const FeatureSetting& f = *settings[i];
      const FeatureId id = t->features[i];
      const double meas = FeatureValue(m, id);
      if (!std::isfinite(meas)) {
        *why = "sweep '" + sweep.name + "': measured " + std::string(FeatureName(id)) +
               " is not finite in bin " + std::to_string(b);
        return false;
      }
      double sigma = f.sigma;
      if (f.sigma_auto) {
        const double s = sweep.noise_m;
        // The bin's own revolution-to-revolution scatter, where the raw channels gave it.
        const bool has = b < sweep.scatter.size() && sweep.scatter[b].revs >= 3;
        const BinScatter sc = has ? sweep.scatter[b] : BinScatter{};
        const double nd = std::max(1, dft_revs);
        switch (id) {
          case FeatureId::kPpX: case FeatureId::kPpY:
            // max and min each carry one sample's noise; an irregular bin's extremes wander by
            // the per-revolution scatter of pk-pk.
            sigma = std::max(std::sqrt(2.0) * s, id == FeatureId::kPpX ? sc.pp_x : sc.pp_y);
            break;
          case FeatureId::kMeanX: case FeatureId::kMeanY:
            sigma = s / std::sqrt(static_cast<double>(nrevs) * spr);
            break;
          case FeatureId::kPhase1xX: case FeatureId::kPhase1xY: {
            // The 1X vector's scatter across it, over its length: 2 s sqrt(2/n) / amp (pk-pk),
            // or the revolutions' own 1X scatter averaged over the DFT's revolutions.
            const bool x = id == FeatureId::kPhase1xX;
            const double amp = FeatureValue(m, x ? FeatureId::kAmp1xX : FeatureId::kAmp1xY);
            const double spread = std::max(2.0 * s * std::sqrt(2.0 / n),
                                           2.0 * (x ? sc.v1x_x : sc.v1x_y) / std::sqrt(2.0 * nd));
            const double rad = amp > 0 ? spread / amp : kPi;
            sigma = std::min(180.0, rad * 180.0 / kPi);
            break;
          }
          case FeatureId::kAmp1xX: case FeatureId::kAmp1xY:
            sigma = std::max(2.0 * s * std::sqrt(2.0 / n),
                             2.0 * (id == FeatureId::kAmp1xX ? sc.v1x_x : sc.v1x_y) /
                                 std::sqrt(2.0 * nd));
            break;
          default:  // other DFT amplitudes, pk-pk: 2 s sqrt(2/n)
            sigma = 2.0 * s * std::sqrt(2.0 / n);
        }
      }
      sigma = std::max(sigma, f.floor);
      // A flagged (non-stationary) bin: its model error counts too (bin_selection.h).
      if (b < sweep.bin_sigma_factor.size()) sigma *= sweep.bin_sigma_factor[b];
      if (!(sigma > 0)) {
        *why = "features." + f.name + ": sigma is 0 for sweep '" + sweep.name +
               "' (give sigma or a floor > 0)";
        return false;
      }
      t->sigma.push_back(sigma);
      t->sigma_data.push_back(sigma);
      t->sigma_model.push_back(0.0);
      t->scale.push_back(std::sqrt(f.weight) / sigma);
      t->bias.push_back(0.0);
    }
  }
  return true;
}

}  // namespace rubid
