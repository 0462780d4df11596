// The least-squares problem of one law: its free parameters (with their fitting scale and
// bounds), the model of each sweep with every fixed value, and the weighted residuals.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "rubid/fit/config.h"
#include "rubid/fit/fit_data.h"
#include "rubid/model/model.h"

namespace rubid {

// A free parameter. Internally u = log(value + offset) (log scale) or u = value; the solver
// works on u, so a positive parameter stays positive and its steps are relative.
struct FreeParameter {
  std::string name;
  bool log = false;
  double offset = 0.0;   // log scale: value = exp(u) - offset (db: 1 um, so db may reach 0)
  double lower = 0.0, upper = 0.0, start = 0.0;  // SI
  bool periodic = false; // beta: no bound for the solver, starts drawn in [lower, upper)

  double ToInternal(double v) const { return log ? std::log(v + offset) : v; }
  // exp(u) - offset can round below 0 at the lower bound u = log(offset): clamp there.
  double FromInternal(double u) const { return log ? std::max(0.0, std::exp(u) - offset) : u; }
  template <typename T>
  T FromInternalT(const T& u) const {
    using std::exp;
    if (!log) return u;
    T v = exp(u) - offset;
    if (!(v > 0.0)) v = T(0.0);
    return v;
  }
};

// The config's free parameters that the law uses, in the config's order. A parameter whose
// value comes from the files (m, c, k, d) starts from the first fitted sweep's value.
bool FreeParameters(const FitConfig& config, ContactLaw law, const std::vector<FitSweep>& fitted,
                    std::vector<FreeParameter>* free, std::string* why);

// The model of a sweep with every fixed value: defaults, the file's rig and clearance, the
// config's values (free parameters hold their start values).
Model BaseModel(const FitConfig& config, ContactLaw law, const FitSweep& sweep);

enum class FeatureId {
  kPpX, kPpY, kMeanX, kMeanY, kAmp1xX, kAmp1xY, kPhase1xX, kPhase1xY,
  kAmp2xX, kAmp2xY, kAmpHalfX, kAmpHalfY,
};
const std::vector<FeatureId>& AllFeatures();
bool FindFeature(std::string_view name, FeatureId* id);
std::string_view FeatureName(FeatureId id);   // "pp_x"
std::string FeatureColumn(FeatureId id);      // "pp_x_um", "phase_1x_x_deg"
bool IsPhase(FeatureId id);                   // in deg, compared modulo 360
double FeatureToUser(FeatureId id, double si);  // m -> um; deg stays deg

template <typename T>
const T& FeatureValue(const FeaturesT<T>& f, FeatureId id) {
  switch (id) {
    case FeatureId::kPpX: return f.pp_x;
    case FeatureId::kPpY: return f.pp_y;
    case FeatureId::kMeanX: return f.mean_x;
    case FeatureId::kMeanY: return f.mean_y;
    case FeatureId::kAmp1xX: return f.amp_1x_x;
    case FeatureId::kAmp1xY: return f.amp_1x_y;
    case FeatureId::kPhase1xX: return f.phase_1x_x;
    case FeatureId::kPhase1xY: return f.phase_1x_y;
    case FeatureId::kAmp2xX: return f.amp_2x_x;
    case FeatureId::kAmp2xY: return f.amp_2x_y;
    case FeatureId::kAmpHalfX: return f.amp_half_x;
    case FeatureId::kAmpHalfY: return f.amp_half_y;
  }
  return f.pp_x;
}

// One sweep's share of the problem: residual (bin b, feature i) at b * features.size() + i is
// scale * (model + bias - measured), scale = sqrt(weight) / sigma; phases differ modulo 360 deg.
// bias is what probe noise adds to a measured feature on average (pk-pk: the extremes of noisy
// samples lie outside the noise-free ones), so that the noise-free model is compared like with
// like; 0 unless computed (NoiseBias in cost.h).
struct SweepTarget {
  const FitSweep* sweep = nullptr;
  Model base;
  std::vector<FeatureId> features;
  std::vector<double> sigma;  // per residual, SI (m or deg): sqrt(sigma_data^2 + sigma_model^2)
  std::vector<double> scale;  // per residual, sqrt(weight) / sigma
  std::vector<double> sigma_data;   // per residual, SI: from the settings (noise, floor, flags)
  std::vector<double> sigma_model;  // per residual, SI: the replay's own spread (0 unless computed)
  std::vector<double> bias;   // per residual, SI: added to the model's feature
  // Per bin: the measured motion is irregular (its revolution scatter of pk-pk exceeds
  // irregular_scatter x the noise's): the bin's residuals count, its derivatives do not.
  std::vector<bool> irregular;
  // The robust loss, applied per bin (bin_loss.h): a bin's features are one group.
  LossKind loss = LossKind::kTrivial;
  double loss_scale = 3.0;
  int irregular_bins() const;
  // Sets sigma_model (one per residual, SI) and with it sigma and scale.
  void SetModelError(const std::vector<double>& model_sigma);
  // Bins with a feature whose sigma_model exceeds its sigma_data.
  std::vector<int> ModelErrorBins() const;
  int num_residuals() const { return static_cast<int>(scale.size()); }
};

// Sigma per residual from the settings (auto: from the sweep's noise estimate; see the docs).
bool MakeSweepTarget(const FitConfig& config, ContactLaw law, const FitSweep& sweep,
                     SweepTarget* target, std::string* why);

// Residuals of a model response against the target's measurements.
template <typename T>
void SweepResiduals(const SweepTarget& target, const std::vector<FeaturesT<T>>& model,
                    T* residuals) {
  const size_t nf = target.features.size();
  for (size_t b = 0; b < model.size(); ++b) {
    for (size_t i = 0; i < nf; ++i) {
      const size_t k = b * nf + i;
      const FeatureId id = target.features[i];
      T diff = FeatureValue(model[b], id) + target.bias[k] -
               FeatureValue(target.sweep->measured[b], id);
      if (IsPhase(id)) {  // the shorter way round; the shift carries no derivative
        double dv;
        if constexpr (std::is_arithmetic_v<T>) dv = diff; else dv = diff.a;
        diff -= 360.0 * std::round(dv / 360.0);
      }
      residuals[k] = diff * target.scale[k];
    }
  }
}

}  // namespace rubid
