// What the benchmarks share: the scenarios, rubid's runs of them through its public API,
// the tight-tolerance references (cached), the pk-pk error measure and the baselines' settings.
#pragma once

#include <benchmark/benchmark.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "baselines/baseline.h"
#include "rubid/simulate/sweep.h"
#include "rubid/util/units.h"

namespace rubid::bench {

// rtol of the reference runs (rubid's Advance) and of rubid's sweeps (the `rubid sweep` default).
constexpr double kReferenceRtol = 1e-12;
constexpr double kRubidRtol = 1e-9;

// Issue 7's stepped sweep: piecewise-linear, Kc = 2000 k, mu = 0.1, e = 0.036 mm, d = 0.1 mm.
Model SweepModel(double db_m);
// lo -> hi by step, then hi -> lo (the top speed twice: the down leg continues from it).
std::vector<double> UpDownSpeeds(double lo, double hi, double step_rpm);

struct Scenario {
  std::string name;  // e.g. "db=0/full"
  Model model;
  std::vector<double> speeds_rpm;
  int settle_revs = 100, measure_revs = 50, samples_per_rev = 128;
  long revolutions() const {
    return static_cast<long>(speeds_rpm.size()) * (settle_revs + measure_revs);
  }
};
// The sweep of the issue at db (0 or 30 um); full: by 10 rpm; quick: by 100 rpm.
Scenario SweepScenario(double db_m, bool full);
// Issue 17's dead-band sweep: the law (piecewise or rebound) with d = 0.2 mm, mu = 0.2 and a
// bearing clearance db, 1200 -> 2000 -> 1200 rpm by 20 rpm, 100 + 50 revolutions, 512 samples a
// revolution. Named "deadband/<law>/db=<um>um".
Scenario DeadBandScenario(ContactLaw law, double db_m);
// Where every sweep starts: the linear (Jeffcott) steady state at the first speed, theta = 0.
State StartOf(const Scenario& s);

// rubid's stepped sweep of a scenario (SteppedSweep from StartOf), features per speed. pk-pk from
// the samples, as the baselines give it (like with like); exact_peaks: the true extremes.
SimulationStatus RubidSweep(const Scenario& s, double rtol, std::vector<Features>* out,
                            SimulationStats* stats = nullptr, bool closed_form = true,
                            bool exact_peaks = false, int taylor_order = 0);

// A reference: rubid at rtol 1e-12, and which of its points to trust. Where a sweep has passed a
// chaotic hold, or sits near the boundary of two attractors' basins, pk-pk depends on rounding
// (rubid at 1e-10, 1e-12 and 1e-13 land on different attractors at 1600 rpm): such a point
// measures the sweep's conditioning, not an integrator's error. A point is trusted where rubid at
// 1e-12 and at 1e-13 agree to kTrustRel.
constexpr double kTrustRel = 1e-8;
struct Reference {
  std::vector<Features> features;  // rtol 1e-12
  std::vector<bool> trusted;
};
// max(|pp_x - ref| / ref, |pp_y - ref| / ref).
double RelPkPkDiff(const Features& got, const Features& ref);
Reference MakeReference(std::vector<Features> tight, const std::vector<Features>& tighter);
// The scenario's reference, computed once per scenario name.
const Reference& ReferenceSweep(const Scenario& s);

// Relative pk-pk error against a reference: max and median over its trusted points of
// max(|pp_x - ref| / ref, |pp_y - ref| / ref); flips counts the trusted points off by more than
// 1e-3 (another branch or attractor: an integrator's failure, not its rounding).
struct PkPkError {
  double max_rel = 0.0;
  double median_rel = 0.0;
  int compared = 0;
  int untrusted = 0;
  int flips = 0;
  int worst_index = -1;
};
PkPkError ComparePkPk(const std::vector<Features>& got, const Reference& ref);

using Sample = SampleT<double>;

// The settled state at rpm on the up-sweep's branch: rubid at rtol 1e-12 steps 1000 -> rpm by
// 10 rpm (100 revolutions each) and holds `revs` more (cached by db, rpm). t = 0 at a mark.
Phase SettledPhase(const Model& model, double rpm, int revs = 200);

// A baseline the binary knows, by name, with the settings chosen for the comparison
// (docs/performance.md says how: pk-pk error comparable to rubid at rtol 1e-9).
struct BaselineConfig {
  std::string name;
  std::function<std::unique_ptr<Baseline>()> make;
};
const std::vector<BaselineConfig>& Baselines();
// The tolerances a named baseline runs at in the benchmarks.
Tolerances BaselineTolerances(const std::string& name);
const BaselineConfig* FindBaseline(const std::string& name);

// One-speed agreement check (1600 rpm, settled contact): the baseline's pk-pk against rubid's
// (rtol 1e-9) must agree within 1e-3 relative. Returns "" or what disagrees; cached.
const std::string& AgreementError(const std::string& baseline, double db_m);

// Benchmark registration (bench_simulate.cpp, bench_sweep.cpp); full: also the 10-rpm sweeps.
void RegisterSimulateBenchmarks();
void RegisterSweepBenchmarks(bool full);
// Continuation (bench_branch.cpp): one branch and the whole picture against a stepped sweep.
void RegisterBranchBenchmarks();
// Their table: CPU seconds of one branch, the whole picture and the stepped sweep, the ratio
// sweep / picture, and issue 18's goals (< 1 s at db = 0, < 5 s with a dead band).
void PrintBranchTable(const std::vector<benchmark::BenchmarkReporter::Run>& runs);
// The fit's benchmarks (bench_fit.cpp), with --rubid_fit.
void RegisterFitBenchmarks();
void RegisterStudyBenchmarks();

}  // namespace rubid::bench
