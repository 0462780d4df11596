// The fit of issue 7: the piecewise law's five parameters (e, beta, db, Kc, mu) fitted to the four
// bundled sweeps (fits/rk4.toml otherwise as it is), with 8 starts and with one; one residual and
// one residual + Jacobian evaluation of every sweep; and the quasi-static alternative (a periodic
// orbit per speed bin by shooting, continued from bin to bin) timed against the replay.
//
// Registered only with --rubid_fit (a full fit takes minutes). Wall time is the fit's figure of
// merit (the starts run in threads), CPU time is the whole process's, so that on a shared machine
// CPU / wall says how much of the two cores the fit actually got.
#include <benchmark/benchmark.h>
#include <ceres/jet.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "bench_common.h"
#include "rubid/fit/config.h"
#include "fit/cost.h"
#include "rubid/fit/fit.h"
#include "rubid/fit/load.h"
#include "rubid/measurements/store.h"
#include "rubid/simulate/simulate_impl.h"
#include "rubid/simulate/sweep_impl.h"
#include "rubid/util/units.h"

namespace rubid::bench {
namespace {

struct FitCase {
  FitConfig config;
  std::vector<FitSweep> fitted, heldout;
  std::string error;
};

// fits/rk4.toml, the piecewise law only, e, beta, db, Kc, mu free; the data read once.
const FitCase& DefaultCase() {
  static const FitCase c = [] {
    FitCase fc;
    const std::string path = std::string(RUBID_SOURCE_DIR) + "/fits/rk4.toml";
    FitOverrides o;
    o.laws = "piecewise";
    o.free = "e,beta,db,Kc,mu";
    if (!LoadFitConfig(path, &fc.config, &fc.error) || !ApplyOverrides(o, &fc.config, &fc.error) ||
        !LoadFitData(fc.config, &fc.fitted, &fc.heldout, &fc.error)) {
      if (fc.error.empty()) fc.error = "cannot read " + path;
    }
    return fc;
  }();
  return c;
}

double Load1() {
  double l[1] = {0.0};
  return getloadavg(l, 1) == 1 ? l[0] : -1.0;
}

// screen: screen_points, budget: solver.start_iterations (-1: the config's).
void BM_Fit(benchmark::State& state, int starts, int screen, int budget) {
  const FitCase& fc = DefaultCase();
  if (!fc.error.empty()) {
    state.SkipWithError(fc.error.c_str());
    return;
  }
  FitConfig config = fc.config;
  config.starts = starts;
  if (screen >= 0) config.screen_points = screen;
  if (budget >= 0) config.solver.start_iterations = budget;
  LawFit fit;
  const double load0 = Load1();
  for (auto _ : state) {
    std::string error;
    if (!FitLaw(config, ContactLaw::kPiecewiseLinear, fc.fitted, {}, nullptr, &fit, &error) ||
        !fit.ok) {
      state.SkipWithError((error.empty() ? fit.message : error).c_str());
      return;
    }
  }
  const FitTiming& t = fit.timing;
  const double sims = static_cast<double>(t.residual_evaluations + t.jacobian_evaluations);
  state.counters["sims_per_s"] = sims / t.wall_s;
  state.counters["res_sims"] = static_cast<double>(t.residual_evaluations);
  state.counters["jac_sims"] = static_cast<double>(t.jacobian_evaluations);
  // Shares of the time inside evaluations (wall time summed over the threads).
  state.counters["jac_share"] = t.jacobian_s / std::max(1e-9, t.jacobian_s + t.residual_s);
  state.counters["ms_per_res"] = 1e3 * t.residual_s / std::max(1L, t.residual_evaluations);
  state.counters["ms_per_jac"] = 1e3 * t.jacobian_s / std::max(1L, t.jacobian_evaluations);
  state.counters["cost"] = fit.cost;
  state.counters["screen_s"] = t.screen_s;
  state.counters["load1"] = 0.5 * (load0 + Load1());
  // The per-start breakdown (task 3 of the issue: where a start's time goes).
  std::printf("\nFit/starts:%d (screen_points %d, start_iterations %d)  wall %.1f s, cost %.6g, %ld residual + %ld Jacobian sweep simulations"
              " (%.1f s + %.1f s inside them, summed over threads)\n",
              starts, config.screen_points, config.solver.start_iterations, t.wall_s, fit.cost, t.residual_evaluations, t.jacobian_evaluations,
              t.residual_s, t.jacobian_s);
  for (const StartOutcome& o : fit.starts) {
    std::printf("  start %d (screen rank %d): cost %.4g -> %.6g, %d iterations, %.1f s; %s\n",
                o.index, o.screen_rank, o.initial_cost, o.cost, o.iterations, o.time_s, o.termination.c_str());
  }
  if (fit.polished) {
    std::printf("  polish: cost %.6g, %d iterations, %.1f s\n", fit.polish.cost,
                fit.polish.iterations, fit.polish.time_s);
  }
  for (const ParameterEstimate& e : fit.parameters) {
    if (!e.free) continue;
    std::printf("  %-5s %.8g +- %.3g %s\n", e.name.c_str(), e.value, e.std_error, e.unit.c_str());
  }
  std::fflush(stdout);
}

// The free parameters and targets of the default case at the configured start (x internal).
struct EvalCase {
  std::vector<FreeParameter> free;
  std::vector<SweepTarget> targets;
  std::vector<double> x;
  std::string error;
};
const EvalCase& DefaultEval() {
  static const EvalCase c = [] {
    EvalCase ec;
    const FitCase& fc = DefaultCase();
    ec.error = fc.error;
    if (!ec.error.empty()) return ec;
    if (!FreeParameters(fc.config, ContactLaw::kPiecewiseLinear, fc.fitted, &ec.free, &ec.error)) {
      return ec;
    }
    ec.targets.resize(fc.fitted.size());
    for (size_t s = 0; s < fc.fitted.size(); ++s) {
      if (!MakeSweepTarget(fc.config, ContactLaw::kPiecewiseLinear, fc.fitted[s], &ec.targets[s],
                           &ec.error)) {
        return ec;
      }
    }
    for (const FreeParameter& f : ec.free) ec.x.push_back(f.ToInternal(f.start));
    return ec;
  }();
  return c;
}

// Residuals and Jacobian of one sweep with Jets of size n (>= the free parameters).
bool JetsOfSize(int n, const SweepTarget& t, const std::vector<FreeParameter>& free,
                const double* x, const ForwardOptions& fwd, double* r, double* J, std::string* why) {
  switch (n) {
    case 5: return EvaluateSweepJets<5>(t, free, x, fwd, r, J, nullptr, why);
    case 6: return EvaluateSweepJets<6>(t, free, x, fwd, r, J, nullptr, why);
    case 8: return EvaluateSweepJets<8>(t, free, x, fwd, r, J, nullptr, why);
  }
  *why = "no Jets of size " + std::to_string(n);
  return false;
}

// One evaluation of all four sweeps: residuals only (double, jet_size 0), or residuals +
// Jacobian with Jets of the given size (the fit uses JetSizeFor(free parameters)).
void BM_Eval(benchmark::State& state, int jet_size) {
  const bool jacobian = jet_size > 0;
  const EvalCase& ec = DefaultEval();
  if (!ec.error.empty()) {
    state.SkipWithError(ec.error.c_str());
    return;
  }
  const ForwardOptions& fwd = DefaultCase().config.forward;
  long revs = 0;
  for (const SweepTarget& t : ec.targets) revs += t.sweep->revolutions() + fwd.settle_revs;
  std::vector<double> r, J;
  for (auto _ : state) {
    for (const SweepTarget& t : ec.targets) {
      std::string why;
      r.resize(t.num_residuals());
      J.resize(r.size() * ec.free.size());
      const bool ok = jacobian ? JetsOfSize(jet_size, t, ec.free, ec.x.data(), fwd, r.data(),
                                            J.data(), &why)
                               : EvaluateSweep(t, ec.free, ec.x.data(), fwd, &r, nullptr, &why);
      if (!ok) {
        state.SkipWithError(why.c_str());
        return;
      }
    }
  }
  if (jacobian) {
    // The Jet pass's values against the double pass's: residuals that differ, and by how much
    // (in residual units: the scaled feature misfit).
    long differ = 0, rows = 0;
    double worst = 0.0;
    for (const SweepTarget& t : ec.targets) {
      std::string why;
      std::vector<double> rd, rj(t.num_residuals()), Jj(rj.size() * ec.free.size());
      if (!EvaluateSweep(t, ec.free, ec.x.data(), fwd, &rd, nullptr, &why) ||
          !JetsOfSize(jet_size, t, ec.free, ec.x.data(), fwd, rj.data(), Jj.data(), &why)) {
        continue;
      }
      for (size_t k = 0; k < rd.size(); ++k) {
        ++rows;
        if (rd[k] != rj[k]) ++differ;
        worst = std::max(worst, std::abs(rd[k] - rj[k]));
      }
    }
    state.counters["value_rows_differ"] = static_cast<double>(differ);
    state.counters["value_rows"] = static_cast<double>(rows);
    state.counters["value_diff_max"] = worst;
  }
  state.counters["sweeps"] = static_cast<double>(ec.targets.size());
  state.counters["revs_per_s"] =
      benchmark::Counter(static_cast<double>(revs) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["jet_size"] = jet_size;
  state.counters["fit_jet_size"] = JetSizeFor(static_cast<int>(ec.free.size()));
}

// One Advance of 200 revolutions at a constant speed (the Taylor path outside the dead band) at
// the fit's tolerances, the default case's start model (piecewise, e, beta, db, Kc, mu free),
// in double (jet 0) or with Jets of 5 (4: the rebound law's size) seeded on the free parameters.
template <typename T>
void AdvanceOnce(const EvalCase& ec, const ForwardOptions& fwd, double rpm) {
  std::vector<T> x(ec.x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    if constexpr (std::is_same_v<T, double>) {
      x[i] = ec.x[i];
    } else {
      x[i] = T(ec.x[i]);
      if (static_cast<int>(i) < T::DIMENSION) x[i].v[i] = 1.0;  // Jets of 4: the first 4
    }
  }
  const ModelT<T> model = ModelAt(ec.targets[0], ec.free, x.data());
  const SpeedProfile hold = SpeedProfile::Constant(rpm);
  PhaseT<T> phase;
  phase.s = LinearSteadyStateT(model, hold.Omega(0.0), 0.0);
  phase.mode = ConsistentMode(model, hold, 0.0, phase.s);
  const std::vector<double> none;
  SimulationStatus st = Advance(model, hold, fwd.integrator, &phase, 200 * 60.0 / rpm, none,
                                static_cast<std::vector<SampleT<T>>*>(nullptr));
  benchmark::DoNotOptimize(phase.s.x);
  if (!st.ok) std::fprintf(stderr, "%s\n", st.message.c_str());
}

void BM_Advance(benchmark::State& state, int jet_size, double rpm) {
  const EvalCase& ec = DefaultEval();
  if (!ec.error.empty()) {
    state.SkipWithError(ec.error.c_str());
    return;
  }
  const ForwardOptions& fwd = DefaultCase().config.forward;
  for (auto _ : state) {
    if (jet_size == 0) {
      AdvanceOnce<double>(ec, fwd, rpm);
    } else if (jet_size == 4) {
      AdvanceOnce<ceres::Jet<double, 4>>(ec, fwd, rpm);
    } else {
      AdvanceOnce<ceres::Jet<double, 5>>(ec, fwd, rpm);
    }
  }
}

// Cost against revolutions: one residual evaluation of the first `bins` bins of d0.1mm_up (the
// record cut after the last of them), so the replay is that much shorter.
void BM_EvalBins(benchmark::State& state, int bins) {
  const FitCase& fc = DefaultCase();
  if (!fc.error.empty()) {
    state.SkipWithError(fc.error.c_str());
    return;
  }
  FitSweep cut = fc.fitted.front();
  bins = std::min<int>(bins, static_cast<int>(cut.bins.size()));
  cut.bins.resize(bins);
  cut.measured.resize(bins);
  if (!cut.scatter.empty()) cut.scatter.resize(bins);
  cut.orbit_bins.clear();
  cut.measured_orbits.clear();
  cut.rev_start_s.resize(cut.bins.back().back() + 2);
  std::vector<FreeParameter> free;
  SweepTarget t;
  std::string why;
  if (!FreeParameters(fc.config, ContactLaw::kPiecewiseLinear, {cut}, &free, &why) ||
      !MakeSweepTarget(fc.config, ContactLaw::kPiecewiseLinear, cut, &t, &why)) {
    state.SkipWithError(why.c_str());
    return;
  }
  std::vector<double> x;
  for (const FreeParameter& f : free) x.push_back(f.ToInternal(f.start));
  std::vector<double> r;
  for (auto _ : state) {
    if (!EvaluateSweep(t, free, x.data(), fc.config.forward, &r, nullptr, &why)) {
      state.SkipWithError(why.c_str());
      return;
    }
  }
  const double revs = cut.revolutions() + fc.config.forward.settle_revs;
  state.counters["revs"] = revs;
  state.counters["revs_per_s"] =
      benchmark::Counter(revs * state.iterations(), benchmark::Counter::kIsRate);
}

// The quasi-static alternative, measured: per bin of a sweep, the periodic orbit at the bin's
// mean speed by Newton shooting on the one-revolution map P (its Jacobian, the monodromy matrix,
// from Jets of size 4 through the event-located integrator), started from the previous bin's
// orbit; then one sampled revolution for its features. Compared with the replay's pk-pk at the
// same parameters (the configured start: the bundled truth's neighbourhood).
using Jet4 = ceres::Jet<double, 4>;
const std::vector<double> kNoSamples;

struct ShootResult {
  bool ok = true;
  std::string message;
  int newton = 0;          // Newton iterations (one-revolution Jet simulations) in all
  int unconverged = 0;     // bins where Newton did not converge (fell back to settling)
  int unstable = 0;        // bins whose orbit has a Floquet multiplier outside the unit circle
  std::vector<Features> features;
};

ShootResult ShootSweep(const Model& model, const FitSweep& sweep, const IntegratorOptions& opt,
                       int spr, int settle_revs) {
  ShootResult res;
  const ModelT<Jet4> mj = CastModel<Jet4>(model, [](double v) { return Jet4(v); });
  State x;  // the orbit's state at theta = 0
  for (size_t b = 0; b < sweep.bins.size(); ++b) {
    const double rpm = sweep.measured[b].speed_rpm;
    const SpeedProfile hold = SpeedProfile::Constant(rpm);
    const double period = 60.0 / rpm;
    if (b == 0) {
      // As the replay starts: the linear steady state, settled settle_revs at the first speed
      // (Newton from the linear state alone can land on another orbit, e.g. one inside the
      // dead band).
      Phase ph;
      ph.s = LinearSteadyState(model, hold.Omega(0.0), 0.0);
      ph.mode = ConsistentMode(model, hold, 0.0, ph.s);
      if (!Advance(model, hold, opt, &ph, settle_revs * period, kNoSamples,
                   static_cast<std::vector<SampleT<double>>*>(nullptr)).ok) {
        res.ok = false;
        res.message = "settling failed";
        return res;
      }
      x = ph.s;
    }
    bool converged = false;
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    for (int it = 0; it < 12 && !converged; ++it) {
      PhaseT<Jet4> ph;
      ph.s.x = Jet4(x.x, 0);
      ph.s.y = Jet4(x.y, 1);
      ph.s.vx = Jet4(x.vx, 2);
      ph.s.vy = Jet4(x.vy, 3);
      ph.mode = ConsistentMode(mj, hold, 0.0, ph.s);
      const SimulationStatus st =
          Advance(mj, hold, opt, &ph, period, kNoSamples, static_cast<std::vector<SampleT<Jet4>>*>(nullptr));
      ++res.newton;
      if (!st.ok) {
        res.ok = false;
        res.message = st.message;
        return res;
      }
      const Jet4* p[4] = {&ph.s.x, &ph.s.y, &ph.s.vx, &ph.s.vy};
      Eigen::Vector4d F;
      const double w = hold.Omega(0.0);
      const Eigen::Vector4d scale(1.0, 1.0, 1.0 / w, 1.0 / w);  // velocities as lengths
      const Eigen::Vector4d x0(x.x, x.y, x.vx, x.vy);
      for (int i = 0; i < 4; ++i) {
        F[i] = p[i]->a - x0[i];
        for (int j = 0; j < 4; ++j) M(i, j) = p[i]->v[j];
      }
      const double size = std::max(std::hypot(x.x, x.vx / w), std::hypot(x.y, x.vy / w));
      // Converged when the map's mismatch is far below the integrator's own error level.
      if (F.cwiseProduct(scale).cwiseAbs().maxCoeff() < 1e-6 * size) {
        converged = true;
        break;
      }
      Eigen::Vector4d dx = (M - Eigen::Matrix4d::Identity()).fullPivLu().solve(-F);
      if (!dx.allFinite()) break;
      // The map is only piecewise smooth (contact, dead band): limit a step to a fifth of the
      // orbit's size so that Newton stays on the branch it continues.
      const double step = dx.cwiseProduct(scale).cwiseAbs().maxCoeff();
      if (step > 0.2 * size) dx *= 0.2 * size / step;
      x.x += dx[0];
      x.y += dx[1];
      x.vx += dx[2];
      x.vy += dx[3];
    }
    if (!converged) {
      // Settle from the last iterate instead (the replay's way), so the sweep continues.
      ++res.unconverged;
      Phase ph;
      ph.s = x;
      ph.mode = ConsistentMode(model, hold, 0.0, ph.s);
      if (!Advance(model, hold, opt, &ph, 40 * period, kNoSamples,
                   static_cast<std::vector<SampleT<double>>*>(nullptr)).ok) {
        res.ok = false;
        res.message = "settling failed";
        return res;
      }
      x = ph.s;
    } else if (M.eigenvalues().cwiseAbs().maxCoeff() > 1.0 + 1e-6) {
      ++res.unstable;
    }
    Phase ph;
    ph.s = x;
    ph.mode = ConsistentMode(model, hold, 0.0, ph.s);
    SynchronousRecord rec;
    if (!SampleRevolutions(model, hold, opt, &ph, 0, 1, spr, &rec).ok) {
      res.ok = false;
      res.message = "sampling failed";
      return res;
    }
    res.features.push_back(ExtractFeatures(rec, FeatureOptions{}));
  }
  return res;
}

void BM_Shooting(benchmark::State& state, std::string sweep_name) {
  const EvalCase& ec = DefaultEval();
  if (!ec.error.empty()) {
    state.SkipWithError(ec.error.c_str());
    return;
  }
  const SweepTarget* target = nullptr;
  for (const SweepTarget& t : ec.targets) {
    if (t.sweep->name == sweep_name) target = &t;
  }
  if (!target) {
    state.SkipWithError(("no sweep " + sweep_name).c_str());
    return;
  }
  const ForwardOptions& fwd = DefaultCase().config.forward;
  // At the generating parameters of the bundled synthetic sweep (its store's synthesis group),
  // where replay and measurement agree; otherwise at the configured start.
  std::vector<double> x = ec.x;
  bool at_truth = false;
  {
    std::vector<Sweep> stored;
    std::string error;
    if (ReadStore(target->sweep->file, false, &stored, &error)) {
      for (const Sweep& sw : stored) {
        if (sw.info.name != sweep_name) continue;
        for (const NamedValue& v : sw.info.synthesis) {
          const double* d = std::get_if<double>(&v.value);
          if (!d) continue;
          for (size_t i = 0; i < ec.free.size(); ++i) {
            const std::string& n = ec.free[i].name;
            if (v.name == n + "_m" || v.name == n + "_rad" || v.name == n + "_N_per_m" ||
                v.name == n) {
              x[i] = ec.free[i].ToInternal(*d);
              at_truth = true;
            }
          }
        }
      }
    }
  }
  const Model model = ModelAt(*target, ec.free, x.data());
  ShootResult shot;
  for (auto _ : state) {
    shot = ShootSweep(model, *target->sweep, fwd.integrator, target->sweep->samples_per_rev,
                      fwd.settle_revs);
    if (!shot.ok) {
      state.SkipWithError(shot.message.c_str());
      return;
    }
  }
  // The replay at the same parameters, timed once for the ratio, and its pk-pk.
  ForwardResult replay;
  std::vector<double> r;
  std::string why;
  const auto t0 = std::chrono::steady_clock::now();
  if (!EvaluateSweep(*target, ec.free, x.data(), fwd, &r, &replay, &why)) {
    state.SkipWithError(why.c_str());
    return;
  }
  const double replay_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const size_t nb = shot.features.size();
  double worst = 0.0, worst_rpm = 0.0, sum = 0.0;
  int off_1um = 0;
  std::printf("\nShooting/%s: bin rpm, pk-pk y replay / shooting (um), where they differ by > 1 um:\n",
              sweep_name.c_str());
  for (size_t b = 0; b < nb; ++b) {
    const double d = std::max(std::abs(replay.features[b].pp_x - shot.features[b].pp_x),
                              std::abs(replay.features[b].pp_y - shot.features[b].pp_y));
    sum += d;
    if (d > worst) {
      worst = d;
      worst_rpm = shot.features[b].speed_rpm;
    }
    if (d > 1e-6) {
      ++off_1um;
      std::printf("  %7.1f rpm  pp_x %7.2f / %7.2f  pp_y %7.2f / %7.2f\n",
                  target->sweep->measured[b].speed_rpm, 1e6 * replay.features[b].pp_x,
                  1e6 * shot.features[b].pp_x, 1e6 * replay.features[b].pp_y,
                  1e6 * shot.features[b].pp_y);
    }
  }
  std::fflush(stdout);
  const double per_iter = state.iterations();
  state.counters["at_truth"] = at_truth;
  state.counters["bins"] = static_cast<double>(nb);
  state.counters["newton_per_bin"] = shot.newton / static_cast<double>(nb);
  state.counters["unconverged"] = shot.unconverged;
  state.counters["unstable"] = shot.unstable;
  state.counters["replay_s"] = replay_s;
  state.counters["replay_revs"] = target->sweep->revolutions() + fwd.settle_revs;
  state.counters["pp_diff_max_um"] = 1e6 * worst;
  state.counters["pp_diff_mean_um"] = 1e6 * sum / std::max<size_t>(1, nb);
  state.counters["worst_rpm"] = worst_rpm;
  state.counters["bins_off_1um"] = off_1um;
  (void)per_iter;
}

}  // namespace

void RegisterFitBenchmarks() {
  benchmark::RegisterBenchmark("Fit/eval/residual", BM_Eval, 0)->Unit(benchmark::kMillisecond);
  for (int n : {5, 6, 8}) {
    benchmark::RegisterBenchmark(("Fit/eval/jacobian/jet:" + std::to_string(n)).c_str(), BM_Eval, n)
        ->Unit(benchmark::kMillisecond);
  }
  for (double rpm : {1300.0, 1600.0}) {
    for (int jet : {0, 4, 5}) {
      const std::string name = "Fit/advance/" + (jet ? "jet:" + std::to_string(jet) : "double") +
                               "/rpm:" + std::to_string(static_cast<int>(rpm));
      benchmark::RegisterBenchmark(name.c_str(), BM_Advance, jet, rpm)
          ->Unit(benchmark::kMillisecond);
    }
  }
  for (int bins : {18, 36, 71}) {
    benchmark::RegisterBenchmark(("Fit/eval/residual/bins:" + std::to_string(bins)).c_str(),
                                 BM_EvalBins, bins)
        ->Unit(benchmark::kMillisecond);
  }
  for (const char* s : {"d0.5mm_up", "d0.5mm_down"}) {
    benchmark::RegisterBenchmark((std::string("Fit/shooting/") + s).c_str(), BM_Shooting,
                                 std::string(s))
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
  }
  // As configured (fits/rk4.toml), screened, and with an iteration budget per start.
  struct Case {
    int starts, screen, budget;
  };
  for (const Case& c : {Case{1, -1, -1}, Case{8, -1, -1}, Case{8, 32, -1}, Case{8, -1, 10}}) {
    const std::string name = "Fit/starts:" + std::to_string(c.starts) +
                             (c.screen >= 0 ? "/screen:" + std::to_string(c.screen) : "") +
                             (c.budget >= 0 ? "/start_iterations:" + std::to_string(c.budget) : "");
    benchmark::RegisterBenchmark(name.c_str(), BM_Fit, c.starts, c.screen, c.budget)
        ->Unit(benchmark::kSecond)
        ->Iterations(1)
        ->Repetitions(1)
        ->UseRealTime()
        ->MeasureProcessCPUTime();
  }
}

}  // namespace rubid::bench
