#include "rubid/fit/run.h"

#include <chrono>
#include <cmath>

#include "fit/cost.h"
#include "rubid/fit/load.h"

namespace rubid {

bool RunFit(const FitConfig& config, const ProgressFn& progress, FitRun* run, std::string* error) {
  const auto t0 = std::chrono::steady_clock::now();
  *run = FitRun{};
  run->config = config;
  if (!config.IsValid(error)) return false;
  if (!ExpandDataPaths(config, &run->data_files, error)) return false;
  if (!LoadFitData(config, &run->fitted, &run->heldout, error)) return false;
  if (progress) {
    progress("fit: " + std::to_string(run->fitted.size()) + " sweep(s) to fit, " +
             std::to_string(run->heldout.size()) + " held out, " +
             std::to_string(config.laws.size()) + " law(s), " + std::to_string(config.starts) +
             " start(s) each");
    for (const auto* list : {&run->fitted, &run->heldout}) {
      for (const FitSweep& s : *list) {
        if (!s.shooting_note.empty()) progress("sweep '" + s.name + "': " + s.shooting_note);
      }
    }
    if (config.forward.start == StartState::kMeasured) {
      for (const auto* list : {&run->fitted, &run->heldout}) {
        for (const FitSweep& s : *list) {
          if (!s.initial_state) {
            progress("sweep '" + s.name + "': " + s.initial_state_note +
                     ": its replay starts from the linear steady state, settled " +
                     std::to_string(config.forward.settle_revs) + " revolutions");
          }
        }
      }
    }
  }
  // Every law's settings against the data first, so that a problem with the last law does not
  // surface after the first law's fit.
  for (ContactLaw law : config.laws) {
    std::vector<FreeParameter> free;
    if (!FreeParameters(config, law, run->fitted, &free, error)) {
      *error = std::string(LawName(law)) + ": " + *error;
      return false;
    }
    for (const auto* list : {&run->fitted, &run->heldout}) {
      for (const FitSweep& s : *list) {
        SweepTarget t;
        if (!MakeSweepTarget(config, law, s, &t, error)) return false;
      }
    }
  }
  for (ContactLaw law : config.laws) {
    LawFit fit;
    if (!FitLaw(config, law, run->fitted, run->heldout, progress, &fit, error)) return false;
    run->laws.push_back(std::move(fit));
  }
  // A law stopped short of another's rms descends once more from that one's estimates; the
  // sources are the first pass's fits, so that the order of the laws does not matter.
  const std::vector<LawFit> first = config.solver.cross_law_ratio > 0 ? run->laws : std::vector<LawFit>{};
  for (size_t i = 0; i < first.size(); ++i) {
    const LawFit* from = CrossLawSource(first, first[i], config.solver.cross_law_ratio);
    if (from && !ReseedFromLaw(config, run->fitted, run->heldout, *from, progress, &run->laws[i], error)) {
      return false;
    }
  }
  run->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

bool ReplayRmsAt(const FitConfig& config, const std::vector<FitSweep>& fitted, ContactLaw law,
                 const Model& at, double* rms, std::string* error) {
  FitConfig c = config;
  c.free.clear();
  Model values = at;  // FindParameter wants a mutable model
  for (const std::string& name : ParameterNames()) {
    if (const double* v = FindParameter(values, name)) c.parameters[name].value = *v;
  }
  c.rebound_friction = at.rebound_friction;
  const std::vector<FreeParameter> none;
  double ss = 0.0;
  std::size_t n = 0;
  for (const FitSweep& s : fitted) {
    SweepTarget t;
    std::vector<double> r;
    if (!MakeSweepTarget(c, law, s, &t, error)) return false;
    if (c.noise_bias && !ComputeNoiseBias(&t, none, nullptr, c.forward, c.noise_bias_draws, error)) return false;
    if (!EvaluateSweep(t, none, nullptr, c.forward, &r, nullptr, error)) return false;
    for (double v : r) ss += v * v;
    n += r.size();
  }
  *rms = n > 0 ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
  return true;
}

}  // namespace rubid
