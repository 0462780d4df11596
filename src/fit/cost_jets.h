// EvaluateSweepJets<N> (instantiated once per Jet size in cost_jet_<N>.cpp, so that the heavy
// template instantiations compile in parallel).
#pragma once

#include <ceres/jet.h>

#include <algorithm>

#include "fit/cost.h"
#include "fit/forward_impl.h"

namespace rubid {

template <int N>
bool EvaluateSweepJets(const SweepTarget& target, const std::vector<FreeParameter>& free,
                       const double* x, const ForwardOptions& forward, double* residuals,
                       double* jacobian, int* dropped_bins, std::string* why) {
  using Jet = ceres::Jet<double, N>;
  const int p = static_cast<int>(free.size());
  if (p > N) {
    *why = "internal: " + std::to_string(p) + " parameters for Jets of size " + std::to_string(N);
    return false;
  }
  std::vector<Jet> xj(p);
  for (int i = 0; i < p; ++i) xj[i] = Jet(x[i], i);
  ForwardResultT<Jet> fr;
  std::vector<Jet> r;
  if (!ReplayResiduals(target, ModelAt(target, free, xj.data()), forward, &fr, &r, why)) {
    return false;
  }
  if (dropped_bins) {
    *dropped_bins = static_cast<int>(
        std::count(fr.derivatives_dropped.begin(), fr.derivatives_dropped.end(), true));
  }
  const int m = target.num_residuals();
  for (int k = 0; k < m; ++k) {
    residuals[k] = r[k].a;
    const bool use = !target.irregular[k / target.features.size()];
    for (int i = 0; i < p; ++i) jacobian[k * p + i] = use ? r[k].v[i] : 0.0;
  }
  return true;
}

}  // namespace rubid
