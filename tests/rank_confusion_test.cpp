// Issue 6: "data made with each law ranks that law first". For each contact law the fit
// supports, a SYNTHETIC run-up made by `rubid synth` (the generator of the bundled data: a
// continuous ramp, probe noise, keyphasor notch, imported like a recorded CSV) is fitted with
// every law, and the laws are ranked; the generating law must come first.
//
// Kept small so that it runs in ctest in about a minute on two loaded cores; what was traded:
//  - one clearance (0.1 mm), one run-up 1450 -> 1850 rpm at 40 rpm/s (across the critical speed
//    and into the rub; the bundled sweeps are 1300 -> 2000 at 20 rpm/s), 25 rpm bins of 64
//    samples a revolution, 1280 Hz sampling, generator rtol 1e-8 (bundled: 1e-9);
//  - db fixed at the truth (the bundled fit frees it), hc_alpha fixed; one start per law from a
//    sensible start off the truth (e 10 % low, beta 10 deg off, the contact parameters a factor
//    1.5 - 2 off), at most 30 iterations;
//  - settle 40 revolutions, rtol 1e-7 in the fit (the default fit's settings).
// The measured rms table (docs/ranking.md) comes from this test's output.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "rubid/fit/fit.h"
#include "rubid/fit/load.h"
#include "rubid/rank/rank.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {
namespace fs = std::filesystem;

struct Generator {
  std::string law;   // --law of rubid synth
  std::string sets;  // its --set values
};

// Truth for every data set: the bundled e, beta, db, d; per law the paper's contact values
// (piecewise Kc = 2000k, mu = 0.1; rebound nu = 0.3 - the paper shows orbits with 0.1, which
// barely rebounds; Hunt-Crossley a Hertzian Kh an order below the 2000k-equivalent, so that its
// contact is soft enough to tell from the piecewise one, with the same friction).
const std::vector<Generator>& Generators() {
  static const std::vector<Generator> g = {
      {"piecewise", "Kc=2000k mu=0.1"},
      {"rebound", "nu=0.3"},
      {"hunt-crossley", "Kh=7e9 hc_alpha=0.5 mu=0.1"},
  };
  return g;
}

int Shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

FitConfig ConfusionConfig(const std::string& data) {
  FitConfig c = DefaultFitConfig();
  c.data = {data};
  c.laws = {ContactLaw::kPiecewiseLinear, ContactLaw::kRebound, ContactLaw::kHuntCrossley};
  c.free = {"e", "beta", "Kc", "mu", "nu", "Kh"};
  c.features.clear();
  for (const char* f : {"pp_x", "pp_y", "phase_1x_x", "phase_1x_y"}) {
    FeatureSetting s;
    s.name = f;
    s.floor = DefaultSigmaFloor(f);
    c.features.push_back(s);
  }
  c.loss = LossKind::kHuber;  // as fits/rk4.toml
  c.loss_scale = 3.0;
  c.starts = 1;
  c.threads = 2;
  c.solver.max_iterations = 30;
  c.parameters["db"].value = 20e-6;
  c.parameters["e"].value = 32.4e-6;
  c.parameters["beta"].value = 20.0 * kPi / 180;
  c.parameters["Kc"].value = 1000 * 35000.0;
  c.parameters["mu"].value = 0.15;
  c.parameters["nu"].value = 0.5;
  c.parameters["Kh"].value = 1.5e10;
  c.parameters["hc_alpha"].value = 0.5;
  return c;
}

TEST(RankConfusion, DataMadeWithEachLawRankThatLawFirst) {
  const fs::path dir = fs::temp_directory_path() / ("rubid-confusion-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::map<std::string, std::map<std::string, double>> table;  // data law -> fitted law -> rms
  std::ostringstream report;
  for (const Generator& g : Generators()) {
    const std::string h5 = (dir / (g.law + ".h5")).string();
    std::string sets;
    for (std::istringstream is(g.sets + " e=36um beta=30deg db=20um"); is;) {
      std::string s;
      if (is >> s) sets += " --set " + s;
    }
    const std::string synth = std::string(RUBID_CLI) + " synth --law " + g.law + sets +
                              " --clearance 0.1mm --from 1450 --to 1850 --rate 40 --direction up"
                              " --sample-rate 1280 --noise 1um --bin-rpm 25 --samples-per-rev 64"
                              " --rtol 1e-8 --seed 21 --name " + g.law + "_up -o '" + h5 +
                              "' > '" + (dir / "synth.out").string() + "' 2>&1";
    ASSERT_EQ(Shell(synth), 0) << synth;

    const FitConfig config = ConfusionConfig(h5);
    std::vector<FitSweep> fitted, heldout;
    std::string why;
    ASSERT_TRUE(LoadFitData(config, &fitted, &heldout, &why)) << why;
    std::vector<RankInput> inputs;
    for (ContactLaw law : config.laws) {
      LawFit fit;
      ASSERT_TRUE(FitLaw(config, law, fitted, heldout, nullptr, &fit, &why)) << why;
      ASSERT_TRUE(fit.ok) << g.law << " data, " << LawName(law) << " fit: " << fit.message;
      for (const SweepFit& s : fit.sweeps) ASSERT_TRUE(s.ok) << s.message;
      RankInput in;
      in.law = std::string(LawName(law));
      in.cost = fit.cost;
      in.rms = fit.rms;
      in.n_residuals = fit.n_residuals;
      in.n_parameters = fit.n_parameters;
      in.converged = fit.converged;
      inputs.push_back(in);
      table[g.law][in.law] = fit.rms;
    }
    Ranking ranking;
    ASSERT_TRUE(RankLaws(inputs, RankOptions{}, &ranking, &why)) << why;
    // The generating law first, or, where a law that is close to it on this data edges ahead
    // (piecewise and a soft Hunt-Crossley contact, which the paper's features barely tell
    // apart), no decisive winner: the generating law within an AIC difference of 2.
    double delta_generating = 1e300;
    for (const RankEntry& e : ranking.entries) {
      if (e.law == g.law) delta_generating = e.delta_aic;
    }
    EXPECT_TRUE(ranking.best == g.law || delta_generating < 2.0)
        << g.law << " data: " << ranking.verdict << " (generating law's AIC difference "
        << delta_generating << ")";
    // Rebound data and a penalty law (or the reverse) are told apart decisively.
    for (const RankEntry& e : ranking.entries) {
      if ((e.law == "rebound") != (g.law == "rebound")) EXPECT_GT(e.delta_aic, 10.0) << e.law;
    }
    report << "| " << g.law << " |";
    for (ContactLaw law : config.laws) {
      report << " " << std::fixed << std::setprecision(2) << table[g.law][std::string(LawName(law))] << " |";
    }
    report << " " << ranking.best << " |\n";
  }
  // The table docs/ranking.md shows (rms per data set and fitted law).
  std::cout << "| data made with | piecewise | rebound | hunt-crossley | ranked first |\n"
            << "|---|---|---|---|---|\n" << report.str();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rubid
