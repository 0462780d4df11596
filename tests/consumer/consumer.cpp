// Uses the installed library as docs/library.md shows: a stepped sweep below the clearance
// against the linear (Jeffcott) steady state, then a small fit of a bundled store.
// Usage: consumer STORE.h5. Exit 0 when both agree with what they must.
#include <rubid/fit/config.h>
#include <rubid/fit/run.h>
#include <rubid/simulate/simulate.h>
#include <rubid/simulate/sweep.h>
#include <rubid/version.h>

#include <cmath>
#include <iostream>

int main(int argc, char** argv) {
  if (argc != 2) return std::cerr << "usage: consumer STORE.h5\n", 2;
  std::cout << "rubid " << RUBID_VERSION << "\n";
  // Simulate: a free rotor (clearance out of reach) at 1000 rpm is the linear steady state.
  rubid::Model model;
  model.d = 1e-2;
  rubid::SweepOptions sweep;
  rubid::Phase phase;
  std::vector<rubid::SweepPoint> points;
  const double rpm = 1000.0;
  if (!rubid::Settle(model, rpm, rubid::StartState::kLinear, 0, sweep.integrator, &phase).ok ||
      !rubid::SteppedSweep(model, {rpm}, sweep, &phase, &points).ok || points.size() != 1) {
    return std::cerr << "simulation failed\n", 1;
  }
  const double pp = points[0].features.pp_x;
  const double linear = rubid::LinearSteadyPkPk(model, rpm * 2 * M_PI / 60);
  std::cout << "pk-pk x at 1000 rpm: " << pp * 1e6 << " um, linear " << linear * 1e6 << " um\n";
  if (!(std::abs(pp - linear) <= 1e-6 * linear)) return std::cerr << "pk-pk off\n", 1;

  // Fit: the built-in configuration on one store below the rub: e, beta, db, one start.
  rubid::FitConfig config;
  std::string error;
  if (!rubid::LoadBuiltinFitConfig(&config, &error)) return std::cerr << error << "\n", 1;
  config.data = {argv[1]};
  config.sweeps = {"d0.5mm_up"};
  rubid::FitOverrides overrides;  // as `rubid fit --laws piecewise --free e,beta,db`
  overrides.laws = "piecewise";
  overrides.free = "e,beta,db";
  if (!rubid::ApplyOverrides(overrides, &config, &error)) return std::cerr << error << "\n", 1;
  rubid::IgnoreUnusedParameters(&config, false);  // the built-in [parameters.nu] block
  config.starts = 1;
  config.uncertainty.profile.clear();
  config.bins.all.range = rubid::SpeedInterval{1310.0, 1400.0};
  rubid::FitRun run;
  if (!rubid::RunFit(config, nullptr, &run, &error)) return std::cerr << error << "\n", 1;
  if (run.laws.size() != 1 || !run.laws[0].ok) return std::cerr << "fit failed\n", 1;
  double e = 0.0;
  for (const auto& p : run.laws[0].parameters) e = p.name == "e" ? p.value : e;
  std::cout << "e = " << e * 1e6 << " um (bundled truth 36 um), rms " << run.laws[0].rms << "\n";
  return std::abs(e - 36e-6) < 1e-6 ? 0 : 1;
}
