// EvaluateSweepJets<N> (instantiated once per Jet size in cost_jet_<N>.cpp, so that the heavy
// template instantiations compile in parallel).
#pragma once

#include <ceres/jet.h>

#include <algorithm>
#include <exception>

#include "rubid/fit/cost.h"
#include "rubid/fit/forward_impl.h"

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
  const ModelT<Jet> model = ModelAt(target, free, xj.data());
  ForwardResultT<Jet> fr;
  SimulationStatus st;
  try {
    st = SimulateSweep(model, *target.sweep, forward, &fr);
  } catch (const std::exception& e) {
    st = {false, std::string("sweep '") + target.sweep->name + "': " + e.what()};
  }
  if (!st.ok) {
    *why = st.message;
    return false;
  }
  const int m = target.num_residuals();
  std::vector<Jet> r(m);
  SweepResiduals(target, fr.features, r.data());
  if (dropped_bins) {
    *dropped_bins = static_cast<int>(
        std::count(fr.derivatives_dropped.begin(), fr.derivatives_dropped.end(), true));
  }
  for (int k = 0; k < m; ++k) {
    if (!std::isfinite(r[k].a)) {
      *why = "sweep '" + target.sweep->name + "': non-finite residual " + std::to_string(k);
      return false;
    }
    residuals[k] = r[k].a;
    for (int i = 0; i < p; ++i) jacobian[k * p + i] = r[k].v[i];
  }
  return true;
}

}  // namespace rubid
