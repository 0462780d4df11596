// `rubid fit` end to end: data made by `rubid synth` (probe noise, keyphasor, import) with known
// parameters, fitted from other start values; the output files; refusals before any work.
#include <hdf5.h>
#include <gtest/gtest.h>

#include "rubid/fit/output.h"
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct CliRun {
  int code;
  std::string out;  // stdout and stderr together
};

CliRun Rubid(const std::string& args, const fs::path& dir) {
  const fs::path log = dir / "log.txt";
  const std::string cmd = "cd '" + dir.string() + "' && '" + RUBID_CLI + "' " + args + " > '" +
                          log.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream is(log);
  std::stringstream ss;
  ss << is.rdbuf();
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ss.str()};
}

std::string Slurp(const fs::path& p) {
  std::ifstream is(p);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

class FitCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("rubid_fit_cli_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    // Truth: Kc = 2000 k, mu = 0.1, e = 36 um, beta = 30 deg at 0.1 mm; 1 um probe noise.
    const std::string common =
        "synth --law piecewise --set Kc=2000k mu=0.1 e=36um beta=30deg --clearance 0.1mm "
        "--rate 40 --bin-rpm 20 --samples-per-rev 32 --settle-revs 40 --rtol 1e-8 ";
    CliRun a = Rubid(common + "--from 1900 --to 1550 --direction down --seed 3 --name down -o s.h5", dir_);
    ASSERT_EQ(a.code, 0) << a.out;
    CliRun b = Rubid(common + "--from 1550 --to 1750 --direction up --seed 4 --name up --append -o s.h5", dir_);
    ASSERT_EQ(b.code, 0) << b.out;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static void WriteConfig(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
  }
  static fs::path dir_;
};
fs::path FitCli::dir_;

constexpr const char* kConfig = R"(data = ["s.h5"]
heldout = ["up"]
laws = ["piecewise"]
free = ["e", "beta", "mu"]
starts = 2
loss = "huber"
[parameters.e]
value = "30um"
[parameters.beta]
value = "10deg"
[parameters.mu]
value = 0.2
[features.pp_x]
[features.pp_y]
[features.phase_1x_x]
[features.phase_1x_y]
[simulation]
settle_revs = 30
)";

TEST_F(FitCli, RoundTripFromSynthRecoversTheParameters) {
  WriteConfig("c.toml", kConfig);
  const CliRun r = Rubid("fit c.toml -o out", dir_);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("start 2/2 done"), std::string::npos) << "progress on stderr\n" << r.out;
  EXPECT_NE(r.out.find("wrote out/result.json"), std::string::npos) << r.out;
  std::ifstream is(dir_ / "out" / "result.json");
  ASSERT_TRUE(is.good());
  const json res = json::parse(is);
  EXPECT_EQ(res["format"], "rubid-fit-result");
  EXPECT_EQ(res["settings"]["laws"][0], "piecewise");
  ASSERT_EQ(res["sweeps"].size(), 2u);
  EXPECT_EQ(res["sweeps"][0]["name"], "down");
  EXPECT_TRUE(res["sweeps"][0]["synthetic"].get<bool>());
  EXPECT_FALSE(res["sweeps"][0]["heldout"].get<bool>());
  EXPECT_TRUE(res["sweeps"][1]["heldout"].get<bool>());
  EXPECT_EQ(res["sweeps"][0]["measured"]["pp_x_um"].size(), res["sweeps"][0]["n_bins"].get<size_t>());
  EXPECT_FALSE(res["sweeps"][0]["orbits"].empty()) << "measured orbits from the raw channels";
  ASSERT_EQ(res["models"].size(), 1u);
  const json& m = res["models"][0];
  EXPECT_EQ(m["law"], "piecewise");
  EXPECT_TRUE(m["converged"].get<bool>());
  EXPECT_EQ(m["n_parameters"], 3);
  EXPECT_EQ(m["starts"].size(), 2u);
  EXPECT_LT(m["rms"].get<double>(), 1.5);
  ASSERT_TRUE(m["heldout_rms"].is_number()) << "the held-out run-up is scored";
  EXPECT_LT(m["heldout_rms"].get<double>(), 3.0);
  // Each parameter inside its 95 % interval, the intervals narrow: e to 1 %, beta to 2 deg,
  // mu to +-0.02 (measured: 0.04 %, 0.4 deg, 0.008).
  const double truth[] = {36e-6, 30.0 * 3.14159265358979 / 180, 0.1};
  const char* names[] = {"e", "beta", "mu"};
  for (int i = 0; i < 3; ++i) {
    const json& p = m["parameters"][names[i]];
    ASSERT_TRUE(p["identifiable"].get<bool>()) << names[i] << ": " << p["reason"];
    const double lo = p["ci95"][0], hi = p["ci95"][1];
    EXPECT_LE(lo, truth[i]) << names[i];
    EXPECT_GE(hi, truth[i]) << names[i];
    EXPECT_GT(p["stderr"].get<double>(), 0.0);
  }
  EXPECT_LT((m["parameters"]["e"]["ci95"][1].get<double>() - m["parameters"]["e"]["ci95"][0].get<double>()) / 2 / 36e-6, 0.01);
  EXPECT_LT((m["parameters"]["beta"]["ci95"][1].get<double>() - m["parameters"]["beta"]["ci95"][0].get<double>()) / 2, 2.0 * 3.14159265 / 180);
  EXPECT_LT((m["parameters"]["mu"]["ci95"][1].get<double>() - m["parameters"]["mu"]["ci95"][0].get<double>()) / 2, 0.02);
  EXPECT_FALSE(m["parameters"]["Kc"]["free"].get<bool>());
  EXPECT_EQ(m["parameters"]["Kc"]["reason"], "fixed");
  ASSERT_EQ(m["curves"].size(), 2u);
  EXPECT_EQ(m["curves"][0]["pp_y_um"].size(), res["sweeps"][0]["n_bins"].get<size_t>());
  EXPECT_FALSE(m["orbits"].empty());
  EXPECT_EQ(m["correlation"]["names"].size(), 3u);
  EXPECT_EQ(m["singular_values"].size(), 3u);
  // Per-bin weighted residuals, one per bin and feature: their rms is the sweep's own.
  for (std::size_t j = 0; j < m["sweeps"].size(); ++j) {
    const json& sw = m["sweeps"][j];
    double ss = 0;
    int n = 0;
    ASSERT_EQ(sw["residuals"].size(), 4u) << "pp_x, pp_y and the two 1X phases";
    for (const auto& col : sw["residuals"]) {
      EXPECT_EQ(col.size(), res["sweeps"][j]["n_bins"].get<size_t>());
      for (const auto& v : col) ss += v.get<double>() * v.get<double>(), ++n;
    }
    EXPECT_EQ(n, sw["n_residuals"].get<int>());
    EXPECT_NEAR(std::sqrt(ss / n), sw["rms"].get<double>(), 1e-9 * sw["rms"].get<double>());
  }
  // The fit ranks: the verdict and where the misfit sits, in result.json and on stdout.
  EXPECT_EQ(res["fit_quality"]["level"], "within the noise");
  ASSERT_EQ(res["misfit"].size(), 1u);
  EXPECT_EQ(res["misfit"][0]["law"], "piecewise");
  EXPECT_NE(r.out.find("verdict: only piecewise was fitted"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("misfit of piecewise"), std::string::npos) << r.out;

  // fit.h5: the fitted curves per sweep and law, readable with the HDF5 C API.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen((dir_ / "out" / "fit.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (const char* path : {"/sweeps/down/fitted/piecewise/pp_x_um", "/sweeps/down/measured/pp_y_um",
                           "/sweeps/up/fitted/piecewise/orbit_x_um", "/models/piecewise/value"}) {
    EXPECT_GT(H5Lexists(f, path, H5P_DEFAULT), 0) << path;
  }
  const hid_t d = H5Dopen2(f, "/sweeps/down/fitted/piecewise/pp_x_um", H5P_DEFAULT);
  const hid_t s = H5Dget_space(d);
  EXPECT_EQ(H5Sget_simple_extent_npoints(s), res["sweeps"][0]["n_bins"].get<long>());
  H5Sclose(s);
  H5Dclose(d);
  H5Fclose(f);

  // The full spectra, measured and fitted, one line per bin: a probe's 1X pk-pk lies between
  // the difference and the sum of the forward and reverse 1X (x = Re(Z+ e^{i theta} + Z- e^{-i theta})).
  std::vector<rubid::FitH5Sweep> curves;
  std::string error;
  ASSERT_TRUE(rubid::ReadFitH5Curves((dir_ / "out" / "fit.h5").string(), &curves, &error)) << error;
  ASSERT_EQ(curves.size(), 2u);
  for (const rubid::FitH5Sweep& sw : curves) {
    ASSERT_EQ(sw.fitted.size(), 1u) << sw.name;
    for (const rubid::FitH5Curves* c : {&sw.measured, &sw.fitted[0].second}) {
      const std::size_t K = c->spectrum_order.size();
      ASSERT_EQ(K, 48u) << sw.name;
      ASSERT_EQ(c->spectrum_amp_pp_um.size(), c->speed_rpm.size() * K);
      const std::size_t plus = 24 + 5, minus = 23 - 5;  // +1X, -1X on the 1/6X grid
      ASSERT_DOUBLE_EQ(c->spectrum_order[plus], 1.0);
      ASSERT_DOUBLE_EQ(c->spectrum_order[minus], -1.0);
      for (std::size_t b = 0; b < c->speed_rpm.size(); ++b) {
        const double ap = c->spectrum_amp_pp_um[b * K + plus], am = c->spectrum_amp_pp_um[b * K + minus];
        for (double a1x : {c->amp_1x_x_um[b], c->amp_1x_y_um[b]}) {
          EXPECT_LE(a1x, ap + am + 1e-6) << sw.name << " bin " << b;
          EXPECT_GE(a1x, std::abs(ap - am) - 1e-6) << sw.name << " bin " << b;
        }
      }
    }
  }
  // The report beside it carries the diagnostic figures, measured against the fit.
  std::ifstream html(dir_ / "out" / "report.html");
  std::stringstream page;
  page << html.rdbuf();
  for (const char* title : {"Bode plot", "Polar plot", "Full-spectrum cascade", "Shaft centreline"})
    EXPECT_NE(page.str().find(title), std::string::npos) << title;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "plots" / "cascade-1.svg"));
  // rubid plot draws the same from the fit's folder.
  const CliRun p = Rubid("plot out --kind cascade -o fit_cascade.svg", dir_);
  ASSERT_EQ(p.code, 0) << p.out;
  const std::string svg = Slurp(dir_ / "fit_cascade.svg");
  EXPECT_NE(svg.find("piecewise fit (down)"), std::string::npos);
  EXPECT_NE(svg.find("down measured (down)"), std::string::npos);
}

TEST_F(FitCli, MissingDataIsRefusedWithoutOutput) {
  WriteConfig("missing.toml", kConfig);
  const CliRun r = Rubid("fit missing.toml --data nothing.h5 -o out_missing", dir_);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("data file nothing.h5"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("does not exist"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "out_missing" / "result.json"));
}

TEST_F(FitCli, ContradictionsAreRefusedBeforeAnyWork) {
  WriteConfig("c.toml", kConfig);
  CliRun r = Rubid("fit c.toml --set e=1mm -o out_bad", dir_);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("parameters.e: start value 0.001 m lies outside its bounds"), std::string::npos) << r.out;
  r = Rubid("fit c.toml --free e,Kh -o out_bad", dir_);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("free parameter 'Kh': none of the laws (piecewise) has it"), std::string::npos) << r.out;
  WriteConfig("both.toml", "sweeps = [\"up\"]\n" + std::string(kConfig));
  r = Rubid("fit both.toml -o out_bad", dir_);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("sweep 'up' is both fitted (sweeps) and held out (heldout)"), std::string::npos) << r.out;
  WriteConfig("nosweep.toml", "sweeps = [\"sideways\"]\n" + std::string(kConfig));
  r = Rubid("fit nosweep.toml -o out_bad", dir_);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("sweep 'sideways' (in sweeps) is in none of the data files"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("start 1/"), std::string::npos) << "no fitting started";
  EXPECT_FALSE(fs::exists(dir_ / "out_bad"));
}

}  // namespace
