// The rescue of a fit that ends above the noise (SolverSettings::rescue_points): on a DAQ-like
// run-down from rest whose bearing dead band is wider than e, the record floats in the band
// (pk-pk 2e at every speed) after a short start transient, and a descent from the configured
// start ends on the other branch, at e's lower bound with K_c and mu on their upper bounds
// (calibration study task 9: rms 64.5 on main). Judged against the generating truth.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "rubid/fit/config.h"
#include "rubid/fit/fit.h"
#include "rubid/fit/load.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

namespace fs = std::filesystem;

// Calibration study task 9 (studies/calibration.toml, Sobol point 9, seed 1, a run-down):
// d 0.475 mm, K_c 569.394k, mu 0.16875, db 56.25 um, beta -67.5 deg, e 36 um (the default).
constexpr double kE = 36e-6, kBetaDeg = -67.5;

std::string SynthTask9() {
  const fs::path dir = fs::temp_directory_path() / ("rubid_rescue_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string store = (dir / "task9.h5").string();
  const std::string cmd = std::string(RUBID_CLI) +
                          " synth --from 1100 --to 2100 --direction down --sample-rate 4096"
                          " --noise 0.5um --keyphasor ttl --start rest --dwell 4s --rtol 1e-10"
                          " --seed 1 --clearance 0.475mm --set Kc=569.394k --set mu=0.16875"
                          " --set db=56.25um --set beta=-67.5deg --name record_9 -o " +
                          store + " > " + (dir / "synth.log").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return store;
}

const ParameterEstimate* Find(const LawFit& fit, const std::string& name) {
  for (const ParameterEstimate& p : fit.parameters) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

// fits/rk4.toml's settings with the configured start only and no profile, to keep it fast: that
// start alone ends at rms 65.3 (e 5 um, K_c 50000k, mu 0.6, measured before the rescue); the
// rescue's cheapest screened point descends to the floating branch, rms 0.25.
TEST(FitRescue, RunDownFloatingInTheDeadBandReachesTheNoiseAndTheTruth) {
  FitConfig c;
  std::string why;
  ASSERT_TRUE(LoadBuiltinFitConfig(&c, &why)) << why;
  c.data = {SynthTask9()};
  c.laws = {ContactLaw::kPiecewiseLinear};
  IgnoreUnusedParameters(&c, true);  // nu, as rubid fit --laws piecewise does
  c.starts = 1;
  c.uncertainty.profile.clear();
  c.threads = 2;
  std::vector<FitSweep> fitted, held;
  ASSERT_TRUE(LoadFitData(c, &fitted, &held, &why)) << why;
  LawFit fit;
  ASSERT_TRUE(FitLaw(c, ContactLaw::kPiecewiseLinear, fitted, held, nullptr, &fit, &why)) << why;
  ASSERT_TRUE(fit.ok) << fit.message;
  ASSERT_FALSE(fit.rescue_restarts.empty()) << "the configured start reached the noise by itself";
  EXPECT_LT(fit.rms, 1.5) << "the fit reaches the noise";
  const ParameterEstimate* e = Find(fit, "e");
  const ParameterEstimate* beta = Find(fit, "beta");
  ASSERT_TRUE(e && beta);
  EXPECT_NEAR(e->value, kE, 0.02 * kE);
  EXPECT_NEAR(beta->value * 180.0 / kPi, kBetaDeg, 2.0);
  ASSERT_TRUE(e->identifiable) << e->reason;
  EXPECT_LE(e->ci_lower, kE);
  EXPECT_GE(e->ci_upper, kE);
  std::error_code ec;
  fs::remove_all(fs::path(c.data[0]).parent_path(), ec);
}

}  // namespace
}  // namespace rubid
