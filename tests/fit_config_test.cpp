// The fit configuration: TOML reading with units, command-line overrides, and every
// contradiction refused before any work with its own message.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "rubid/fit/config.h"
#include "rubid/fit/load.h"
#include "rubid/fit/output.h"
#include "rubid/fit/problem.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

// Parses and validates; returns the error ("" when valid).
std::string Problem(const std::string& toml) {
  FitConfig c;
  std::string why;
  if (!ParseFitConfig(toml, "test.toml", &c, &why)) return why;
  if (!c.IsValid(&why)) return why;
  return "";
}

constexpr const char* kData = "data = [\"x.h5\"]\n";

void ExpectRefused(const std::string& toml, const std::string& fragment) {
  const std::string why = Problem(toml);
  EXPECT_NE(why.find(fragment), std::string::npos) << "got: '" << why << "'";
}

TEST(FitConfig, ReadsEverySectionWithUnits) {
  FitConfig c;
  std::string why;
  ASSERT_TRUE(ParseFitConfig(R"(
data = ["a.h5", "b.h5"]
sweeps = ["up"]
heldout = ["down"]
laws = ["piecewise", "rebound"]
free = ["e", "beta", "Kc", "nu"]
starts = 5
threads = 1
screen_points = 24
loss = "huber"
loss_scale = 2.5
derivatives = "numeric"
rebound_friction = true
noise_bias = false
orbit_revs = 3
[parameters.k]
value = "40N/mm"
[parameters.e]
value = "30um"
lower = "10um"
upper = "0.1mm"
[parameters.beta]
value = "30deg"
[parameters.Kc]
value = "1000k"
[features.pp_y]
weight = 2.0
sigma = "1.5um"
[features.phase_1x_x]
floor = "2deg"
[simulation]
start_state = "rest"
settle_revs = 12
rtol = 1e-8
sensitivity_limit = 0
[solver]
max_iterations = 7
start_iterations = 3
[uncertainty]
max_relative_stderr = 0.25
profile = ["Kc"]
profile_refine = 0
)", "full.toml", &c, &why)) << why;
  EXPECT_TRUE(c.IsValid(&why)) << why;
  EXPECT_EQ(c.data.size(), 2u);
  EXPECT_EQ(c.laws.size(), 2u);
  EXPECT_EQ(c.laws[1], ContactLaw::kRebound);
  EXPECT_EQ(c.starts, 5);
  EXPECT_EQ(c.screen_points, 24);
  EXPECT_EQ(c.solver.start_iterations, 3);
  EXPECT_EQ(c.loss, LossKind::kHuber);
  EXPECT_DOUBLE_EQ(c.loss_scale, 2.5);
  EXPECT_EQ(c.derivatives, Derivatives::kNumeric);
  EXPECT_TRUE(c.rebound_friction);
  EXPECT_FALSE(c.noise_bias);
  EXPECT_DOUBLE_EQ(*c.parameters["e"].value, 30e-6);
  EXPECT_DOUBLE_EQ(c.parameters["e"].upper, 1e-4);
  EXPECT_NEAR(*c.parameters["beta"].value, kPi / 6, 1e-15);
  EXPECT_DOUBLE_EQ(*c.parameters["Kc"].value, 1000 * 40000.0) << "2000k uses the file's k";
  ASSERT_EQ(c.features.size(), 2u) << "the table replaces the default pp_x, pp_y";
  EXPECT_EQ(c.features[0].name, "pp_y");
  EXPECT_FALSE(c.features[0].sigma_auto);
  EXPECT_DOUBLE_EQ(c.features[0].sigma, 1.5e-6);
  EXPECT_DOUBLE_EQ(c.features[0].weight, 2.0);
  EXPECT_TRUE(c.features[1].sigma_auto);
  EXPECT_NEAR(c.features[1].floor, 2.0, 1e-12) << "phase floors are kept in deg";
  EXPECT_EQ(c.forward.start, StartState::kRest);
  EXPECT_EQ(c.forward.settle_revs, 12);
  EXPECT_DOUBLE_EQ(c.forward.integrator.rtol, 1e-8);
  EXPECT_DOUBLE_EQ(c.forward.sensitivity_limit, 0.0);
  EXPECT_EQ(c.solver.max_iterations, 7);
  EXPECT_DOUBLE_EQ(c.uncertainty.max_relative_stderr, 0.25);
  ASSERT_EQ(c.uncertainty.profile.size(), 1u);
  EXPECT_EQ(c.uncertainty.profile[0], "Kc");
  EXPECT_EQ(c.uncertainty.profile_refine, 0);
}

TEST(FitConfig, DefaultsAreValidOnceDataIsGiven) {
  FitConfig c = DefaultFitConfig();
  std::string why;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("no data"), std::string::npos) << why;
  c.data = {"x.h5"};
  EXPECT_TRUE(c.IsValid(&why)) << why;
  ASSERT_EQ(c.features.size(), 2u);
  EXPECT_EQ(c.features[0].name, "pp_x");
  EXPECT_EQ(c.features[1].name, "pp_y");
}

TEST(FitConfig, StartStateMeasuredParses) {
  FitConfig c;
  std::string why;
  ASSERT_TRUE(ParseFitConfig(std::string(kData) + "[simulation]\nstart_state = \"measured\"\n",
                             "test.toml", &c, &why)) << why;
  EXPECT_EQ(c.forward.start, StartState::kMeasured);
  ExpectRefused(std::string(kData) + "[simulation]\nstart_state = \"record\"\n",
                "expected \"measured\", \"linear\" or \"rest\"");
}

TEST(FitConfig, RefusesAStartOutsideItsBounds) {
  ExpectRefused(std::string(kData) + "[parameters.e]\nvalue = \"1um\"\nlower = \"5um\"\n",
                "parameters.e: start value 1e-06 m lies outside its bounds [5e-06, 0.0005]");
}

TEST(FitConfig, RefusesAHeldOutSweepThatIsAlsoFitted) {
  ExpectRefused(std::string(kData) + "sweeps = [\"a\", \"b\"]\nheldout = [\"b\"]\n",
                "sweep 'b' is both fitted (sweeps) and held out (heldout)");
}

TEST(FitConfig, RefusesAFreeParameterNoLawHas) {
  ExpectRefused(std::string(kData) + "laws = [\"piecewise\", \"rebound\"]\nfree = [\"e\", \"Kh\"]\n",
                "free parameter 'Kh': none of the laws (piecewise, rebound) has it");
}

TEST(FitConfig, RefusesFrictionInAFrictionlessReboundFit) {
  ExpectRefused(std::string(kData) + "laws = [\"rebound\"]\nfree = [\"e\", \"mu\"]\n",
                "rebound law has friction only with rebound_friction = true");
  EXPECT_EQ(Problem(std::string(kData) +
                    "laws = [\"rebound\"]\nfree = [\"e\", \"mu\"]\nrebound_friction = true\n"),
            "");
}

TEST(FitConfig, RefusesAFixedValueNoLawHas) {
  ExpectRefused(std::string(kData) + "laws = [\"rebound\"]\nfree = [\"e\"]\n[parameters.Kc]\nvalue = \"2000k\"\n",
                "fixed parameter 'Kc' is set, but none of the laws (rebound) has it");
}

TEST(FitConfig, RefusesOtherContradictionsEachWithItsMessage) {
  const std::string d(kData);
  ExpectRefused(d + "[parameters.Kc]\nlower = 0\n", "fitted in log scale, so the lower bound must be > 0");
  ExpectRefused(d + "[parameters.mu]\nlower = 0.5\nupper = 0.2\n", "are empty (need lower < upper)");
  ExpectRefused(d + "free = [\"e\", \"nu\"]\nlaws = [\"rebound\"]\n[parameters.nu]\nupper = 1.5\n",
                "parameters.nu: upper bound 1.5 exceeds 1");
  ExpectRefused(d + "free = [\"e\", \"e\"]\n", "free parameter 'e' listed twice");
  ExpectRefused(d + "free = [\"zeta\"]\n", "free parameter 'zeta' is unknown");
  ExpectRefused(d + "laws = [\"piecewise\", \"piecewise\"]\n", "law 'piecewise' listed twice");
  ExpectRefused(d + "laws = [\"rebound\"]\nfree = [\"Kc\"]\n", "none of the laws (rebound)");
  ExpectRefused(d + "starts = 0\n", "starts must be >= 1");
  ExpectRefused(d + "screen_points = -1\n", "screen_points must be >= 0");
  ExpectRefused(d + "[solver]\nstart_iterations = -2\n", "solver.start_iterations must be >= 0");
  ExpectRefused(d + "[features.pp_x]\nweight = -1\n", "features.pp_x: weight must be > 0");
  ExpectRefused(d + "[features.pp_x]\nsigma = \"0um\"\n", "features.pp_x: sigma must be > 0");
  ExpectRefused(d + "[uncertainty]\nprofile_refine = -1\n", "profile_refine >= 0");
  ExpectRefused(d + "[uncertainty]\nprofile_restarts = -1\n", "profile_restarts >= 0");
  ExpectRefused(d + "[uncertainty]\nmax_rms = 0\n", "max_rms > 0");
  ExpectRefused(d + "replay_spread_draws = -1\n", "replay_spread_draws must be >= 0");
  ExpectRefused(d + "replay_spread_perturbation = 0.1\n", "replay_spread_perturbation must be in");
}

TEST(FitConfig, ParseErrorsNameTheFileLineAndKey) {
  ExpectRefused("data = [\"x.h5\"]\n\nstarts_typo = 3\n", "test.toml:3: starts_typo: unknown setting");
  ExpectRefused("data = [\"x.h5\"]\n[parameters.e]\nvalue = \"36rpm\"\n",
                "test.toml:3: parameters.e.value:");
  ExpectRefused("data = [\"x.h5\"]\nloss = \"l1\"\n", "unknown loss 'l1'");
  ExpectRefused("data = [\"x.h5\"]\nlaws = [\"coulomb\"]\n", "unknown law 'coulomb'");
  ExpectRefused("data = [\"x.h5\"]\n[features.pp_z]\n", "features.pp_z: unknown feature");
  ExpectRefused("data = [\"x.h5\"]\n[parameters.zeta]\nvalue = 1\n", "parameters.zeta: unknown parameter");
  ExpectRefused("data = \"x.h5\"\n", "data: expected an array of strings");
  ExpectRefused("data = [\"x.h5\"\n", "test.toml");  // a TOML syntax error names the file
}

TEST(FitConfig, CommandLineOverrides) {
  FitConfig c;
  std::string why;
  ASSERT_TRUE(ParseFitConfig("data = [\"a.h5\"]\nlaws = [\"piecewise\", \"rebound\"]\n"
                             "free = [\"e\", \"Kc\", \"mu\", \"nu\"]\n[parameters.nu]\nvalue = 0.3\n",
                             "c.toml", &c, &why)) << why;
  FitOverrides o;
  o.data = {"b.h5"};
  o.laws = "piecewise";
  o.sets = {"Kc=1500k", "e.lower=10um", "k=40N/mm"};
  o.starts = 3;
  ASSERT_TRUE(ApplyOverrides(o, &c, &why)) << why;
  EXPECT_EQ(c.data, std::vector<std::string>{"b.h5"});
  ASSERT_EQ(c.laws.size(), 1u);
  EXPECT_EQ(c.free, (std::vector<std::string>{"e", "Kc", "mu"})) << "nu dropped with the rebound law";
  EXPECT_DOUBLE_EQ(*c.parameters["Kc"].value, 1500 * 40000.0) << "k is applied first";
  EXPECT_DOUBLE_EQ(c.parameters["e"].lower, 10e-6);
  EXPECT_EQ(c.starts, 3);
  EXPECT_TRUE(c.IsValid(&why)) << why << " (the file's nu value was meant for its laws)";

  FitOverrides bad;
  bad.laws = "piecewise,elastic";
  EXPECT_FALSE(ApplyOverrides(bad, &c, &why));
  EXPECT_NE(why.find("--laws: unknown law 'elastic'"), std::string::npos) << why;
  bad = FitOverrides{};
  bad.sets = {"Kc"};
  EXPECT_FALSE(ApplyOverrides(bad, &c, &why));
  EXPECT_NE(why.find("expected NAME=VALUE"), std::string::npos) << why;
  bad.sets = {"e=3 parsecs"};
  EXPECT_FALSE(ApplyOverrides(bad, &c, &why));
  EXPECT_NE(why.find("--set 'e=3 parsecs'"), std::string::npos) << why;
  bad.sets = {"e.middle=3um"};
  EXPECT_FALSE(ApplyOverrides(bad, &c, &why));
  EXPECT_NE(why.find("unknown field 'middle'"), std::string::npos) << why;
  // A --set value for a parameter no law has is refused (a command-line value is checked).
  bad.sets = {"nu=0.2"};
  ASSERT_TRUE(ApplyOverrides(bad, &c, &why)) << why;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("fixed parameter 'nu' is set, but none of the laws (piecewise)"),
            std::string::npos) << why;
}

TEST(FitConfig, LoadResolvesDataAgainstTheConfigFolderAndNamesMissingFiles) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("rubid_fit_config_" + std::to_string(getpid()));
  fs::create_directories(dir / "fits");
  {
    std::ofstream(dir / "fits" / "c.toml") << "data = [\"../data/none.h5\"]\n";
  }
  FitConfig c;
  std::string why;
  ASSERT_TRUE(LoadFitConfig((dir / "fits" / "c.toml").string(), &c, &why)) << why;
  ASSERT_EQ(c.data.size(), 1u);
  EXPECT_EQ(c.data[0], (dir / "data" / "none.h5").lexically_normal().string());
  std::vector<std::string> paths;
  EXPECT_FALSE(ExpandDataPaths(c, &paths, &why));
  EXPECT_NE(why.find("data file " + c.data[0]), std::string::npos) << why;
  EXPECT_NE(why.find("does not exist"), std::string::npos) << why;
  c.data = {(dir / "data" / "*.h5").string()};
  EXPECT_FALSE(ExpandDataPaths(c, &paths, &why));
  EXPECT_NE(why.find("matches no file"), std::string::npos) << why;
  EXPECT_FALSE(LoadFitConfig((dir / "missing.toml").string(), &c, &why));
  EXPECT_NE(why.find("missing.toml: cannot open"), std::string::npos) << why;
  fs::remove_all(dir);
}

TEST(FitConfig, BundledDefaultIsValid) {
  FitConfig c;
  std::string why;
  ASSERT_TRUE(LoadFitConfig(std::string(RUBID_SOURCE_DIR) + "/fits/rk4.toml", &c, &why)) << why;
  EXPECT_TRUE(c.IsValid(&why)) << why;
  EXPECT_EQ(c.laws.size(), 2u);
  std::vector<std::string> paths;
  EXPECT_TRUE(ExpandDataPaths(c, &paths, &why)) << why;
  EXPECT_EQ(paths.size(), 2u);
}

TEST(FitConfig, BuiltinIsFitsRk4Toml) {
  // CMake embeds the file at configure time; a stale copy would fit something else than the
  // file the docs describe.
  std::ifstream is(std::string(RUBID_SOURCE_DIR) + "/fits/rk4.toml", std::ios::binary);
  std::stringstream file;
  file << is.rdbuf();
  ASSERT_FALSE(file.str().empty());
  EXPECT_TRUE(BuiltinFitConfigText() == file.str())
      << "the built-in config differs from fits/rk4.toml: re-run cmake";
  FitConfig builtin, loaded;
  std::string why;
  ASSERT_TRUE(LoadBuiltinFitConfig(&builtin, &why)) << why;
  ASSERT_TRUE(LoadFitConfig(std::string(RUBID_SOURCE_DIR) + "/fits/rk4.toml", &loaded, &why)) << why;
  EXPECT_EQ(builtin.laws, loaded.laws);
  EXPECT_EQ(builtin.free, loaded.free);
  EXPECT_EQ(builtin.data.size(), loaded.data.size());
  EXPECT_NE(builtin.source.find("built-in"), std::string::npos) << builtin.source;
}

TEST(FitConfig, ParametersOfLawsNotFittedAreIgnoredWithANote) {
  // A config written for piecewise and rebound, fitted with piecewise only: nu's block and its
  // entry in the free list are ignored, each with a note; before, both were refused.
  const std::string toml = std::string(kData) +
                           "laws = [\"piecewise\"]\nfree = [\"e\", \"Kc\", \"nu\"]\n"
                           "[parameters.nu]\nvalue = 0.3\nlower = 0.0\nupper = 1.0\n"
                           "[parameters.Kh]\nvalue = 1.0e9\n";
  FitConfig c;
  std::string why;
  ASSERT_TRUE(ParseFitConfig(toml, "test.toml", &c, &why)) << why;
  EXPECT_FALSE(c.IsValid(&why));
  const std::vector<std::string> notes = IgnoreUnusedParameters(&c, /*prune_free=*/true);
  EXPECT_TRUE(c.IsValid(&why)) << why;
  EXPECT_EQ(c.free, (std::vector<std::string>{"e", "Kc"}));
  ASSERT_EQ(notes.size(), 3u);
  std::string all;
  for (const std::string& n : notes) all += n + "\n";
  EXPECT_NE(all.find("free parameter 'nu' ignored"), std::string::npos) << all;
  EXPECT_NE(all.find("[parameters.nu] ignored"), std::string::npos) << all;
  EXPECT_NE(all.find("[parameters.Kh] ignored"), std::string::npos) << all;
  EXPECT_NE(all.find("piecewise"), std::string::npos) << all;
}

TEST(FitConfig, LawsOverrideNotesTheDefaultsUnusedBlocks) {
  // The default with --laws piecewise: its [parameters.nu] is noted, the fit valid; --set nu
  // on the same command line is still refused (the user asked for it).
  FitConfig c;
  std::string why;
  ASSERT_TRUE(LoadBuiltinFitConfig(&c, &why)) << why;
  FitOverrides o;
  o.data = {"x.h5"};
  o.laws = "piecewise";
  ASSERT_TRUE(ApplyOverrides(o, &c, &why)) << why;
  const std::vector<std::string> notes = IgnoreUnusedParameters(&c, true);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("[parameters.nu]"), std::string::npos) << notes[0];
  EXPECT_TRUE(c.IsValid(&why)) << why;

  ASSERT_TRUE(LoadBuiltinFitConfig(&c, &why)) << why;
  o.sets = {"nu=0.2"};
  ASSERT_TRUE(ApplyOverrides(o, &c, &why)) << why;
  for (const std::string& n : IgnoreUnusedParameters(&c, true))
    EXPECT_EQ(n.find("nu"), std::string::npos) << "--set nu was ignored: " << n;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("fixed parameter 'nu'"), std::string::npos) << why;
}

TEST(FitConfig, MarksNameTheMarkSourceOfTheReplay) {
  EXPECT_EQ(DefaultFitConfig().forward.marks, MarkSource::kSpline);
  for (const MarkSource m : {MarkSource::kSpline, MarkSource::kLocalQuadratic, MarkSource::kDetected}) {
    FitConfig c;
    std::string why;
    const std::string toml = std::string(kData) + "[simulation]\nmarks = \"" +
                             std::string(MarkSourceName(m)) + "\"\nsmooth_marks_revs = 7\n";
    ASSERT_TRUE(ParseFitConfig(toml, "marks.toml", &c, &why)) << why;
    EXPECT_EQ(c.forward.marks, m);
    EXPECT_EQ(c.forward.smooth_marks_revs, 7);
  }
  ExpectRefused(std::string(kData) + "[simulation]\nmarks = \"cubic\"\n",
                "expected \"spline\", \"local-quadratic\" or \"detected\"");
}

}  // namespace
}  // namespace rubid

namespace rubid {
namespace {

// A value-initialised FitConfig is the documented default (as Ceres' Solver::Options is): every
// parameter's setting, the pk-pk features, the measured start; the same settings JSON as
// DefaultFitConfig() and as a file that sets nothing but data.
TEST(FitConfig, DefaultConstructedIsTheDefault) {
  const FitConfig c{};
  EXPECT_EQ(c.parameters.size(), ParameterNames().size());
  for (const std::string& n : ParameterNames()) EXPECT_EQ(c.parameters.count(n), 1u) << n;
  ASSERT_EQ(c.features.size(), 2u);
  EXPECT_EQ(c.features[0].name, "pp_x");
  EXPECT_EQ(c.features[1].name, "pp_y");
  EXPECT_EQ(c.forward.start, StartState::kMeasured);
  EXPECT_EQ(SettingsJson(c), SettingsJson(DefaultFitConfig()));
  FitConfig parsed;
  std::string why;
  ASSERT_TRUE(ParseFitConfig("data = [\"x.h5\"]\n", "t.toml", &parsed, &why)) << why;
  parsed.data.clear();
  parsed.source.clear();
  EXPECT_EQ(SettingsJson(parsed), SettingsJson(c));
}

}  // namespace
}  // namespace rubid
