#include "rubid/fit/load.h"

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "rubid/fit/forward.h"
#include "rubid/measurements/keyphasor.h"
#include "rubid/features/reduce.h"
#include "rubid/measurements/shaft_angle.h"
#include "rubid/measurements/state_estimate.h"
#include "rubid/measurements/store.h"
#include "rubid/util/units.h"
#include "rubid/features/feature_table.h"

namespace rubid {

bool ExpandDataPaths(const FitConfig& config, std::vector<std::string>* paths, std::string* error) {
  paths->clear();
  const std::string from = config.source.empty() ? "" : " (from " + config.source + ")";
  for (const std::string& d : config.data) {
    if (d.find_first_of("*?[") != std::string::npos) {
      glob_t g;
      const int rc = glob(d.c_str(), 0, nullptr, &g);
      if (rc != 0) {
        globfree(&g);
        *error = "data pattern " + d + from + " matches no file";
        return false;
      }
      for (size_t i = 0; i < g.gl_pathc; ++i) paths->push_back(g.gl_pathv[i]);
      globfree(&g);
    } else {
      if (!std::filesystem::exists(d)) {
        *error = "data file " + d + from + " does not exist";
        return false;
      }
      paths->push_back(d);
    }
  }
  return true;
}

namespace {

// The bin with the largest measured pk-pk y (the rub), and the slowest and fastest bins.
std::vector<int> DefaultOrbitBins(const FitSweep& s) {
  std::vector<int> out;
  int lo = 0, hi = 0, top = 0;
  for (int b = 0; b < static_cast<int>(s.measured.size()); ++b) {
    if (s.measured[b].speed_rpm < s.measured[lo].speed_rpm) lo = b;
    if (s.measured[b].speed_rpm > s.measured[hi].speed_rpm) hi = b;
    if (s.measured[b].pp_y > s.measured[top].pp_y) top = b;
  }
  for (int b : {lo, top, hi}) {
    if (std::find(out.begin(), out.end(), b) == out.end()) out.push_back(b);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The slow-roll runout at the first mark (theta = 0) and its rate there, as the reduction
// subtracts it (reduce.cpp, SubtractSlowRoll): the slowest bin's mean revolution (waveform) or
// its 1X (vector). The rate from the 1X-3X harmonics only: higher ones would amplify the noise.
InitialState RunoutAtFirstMark(const TrackedRecord& tracked, const std::vector<int>& where,
                               const FitSweep& s, SlowRoll mode) {
  int slow = 0;
  for (size_t b = 0; b < s.measured.size(); ++b) {
    if (s.measured[b].speed_rpm < s.measured[slow].speed_rpm) slow = static_cast<int>(b);
  }
  const int S = tracked.record.samples_per_rev;
  std::vector<double> mx(S, 0.0), my(S, 0.0);
  int n = 0;
  for (int r : s.bins[slow]) {
    if (where[r] < 0) continue;
    for (int j = 0; j < S; ++j) {
      mx[j] += tracked.record.x[where[r] * S + j];
      my[j] += tracked.record.y[where[r] * S + j];
    }
    ++n;
  }
  const double omega = 2.0 * kPi / (s.rev_start_s[1] - s.rev_start_s[0]);
  auto at_zero = [&](std::vector<double>& m, double* value, double* rate) {
    for (double& v : m) v /= std::max(n, 1);
    *value = mode == SlowRoll::kWaveform ? m[0] : 0.0;
    *rate = 0.0;
    for (int k = 1; k <= (mode == SlowRoll::kWaveform ? 3 : 1); ++k) {
      double re = 0.0, im = 0.0;  // c_k = (2/S) sum m_j e^{-i k 2 pi j / S}
      for (int j = 0; j < S; ++j) {
        re += m[j] * std::cos(2.0 * kPi * k * j / S) * 2.0 / S;
        im -= m[j] * std::sin(2.0 * kPi * k * j / S) * 2.0 / S;
      }
      if (mode == SlowRoll::kVector) *value = re;
      *rate -= k * im * omega;  // d/dt Re(c_k e^{i k theta}) at theta = 0
    }
  };
  InitialState out;
  at_zero(mx, &out.x_m, &out.vx_m_per_s);
  at_zero(my, &out.y_m, &out.vy_m_per_s);
  return out;
}

// From the raw channels, order-tracked as the reduction does: each bin's revolution scatter, the
// measured orbits of the chosen bins, and the state at the first mark (a measured start).
bool FromRaw(const Sweep& sweep, const std::string& file, const FitConfig& config,
                    FitSweep* out, std::string* error) {
  RawRecord raw;
  if (!ReadRaw(file, sweep.info.name, &raw, error)) return false;
  Revolutions revs;  // the marks the reduction resampled with
  TrackedRecord tracked;
  if (!OrderTrackStored(sweep, raw, &revs, &tracked, error)) return false;
  const int S = tracked.record.samples_per_rev;
  const bool compute_spectra = out->measured_spectra.empty();  // a store from before it
  std::vector<int> where(out->rev_start_s.size(), -1);  // revolution -> tracked index
  for (size_t k = 0; k < tracked.rev_index.size(); ++k) where[tracked.rev_index[k]] = static_cast<int>(k);
  for (const std::vector<int>& list : out->bins) {
    SynchronousRecord rec;
    rec.samples_per_rev = S;
    for (int r : list) {
      const int k = where[r];
      if (k < 0) continue;
      rec.x.insert(rec.x.end(), tracked.record.x.begin() + k * S, tracked.record.x.begin() + (k + 1) * S);
      rec.y.insert(rec.y.end(), tracked.record.y.begin() + k * S, tracked.record.y.begin() + (k + 1) * S);
      rec.rpm.push_back(tracked.record.rpm[k]);
    }
    out->scatter.push_back(RevolutionScatter(rec));
    if (compute_spectra) out->measured_spectra.push_back(rec.rpm.empty() ? FullSpectrum{} : ComputeFullSpectrum(rec));
  }
  SlowRoll slow_roll = SlowRoll::kOff;
  ParseSlowRoll(sweep.info.slow_roll, &slow_roll);
  const InitialState runout = slow_roll == SlowRoll::kOff
                                  ? InitialState{}
                                  : RunoutAtFirstMark(tracked, where, *out, slow_roll);
  std::string why;
  // The replay's own marks (SimulateSweep): the states are estimated at them.
  const int smooth = config.forward.marks == MarkSource::kLocalQuadratic ? config.forward.smooth_marks_revs : 0;
  if (!EstimateInitialState(raw, sweep.info.probe_angle_x_deg, sweep.info.probe_angle_y_deg,
                            smooth, &runout, out, &why)) {
    out->initial_state_note = "no measured start (" + why + ")";
  }
  if (config.forward.shooting != Shooting::kOff) {
    EstimateShootingNodes(raw, sweep.info.probe_angle_x_deg, sweep.info.probe_angle_y_deg, smooth,
                          config.forward.shooting_lead_revs, &runout, out);
  }
  if (config.orbit_revs == 0) return true;
  for (int b : out->orbit_bins) {
    const std::vector<int>& list = out->bins[b];
    const int keep = std::min<int>(config.orbit_revs, static_cast<int>(list.size()));
    SynchronousRecord o;
    o.samples_per_rev = S;
    for (size_t i = list.size() - keep; i < list.size(); ++i) {
      const auto it = std::find(tracked.rev_index.begin(), tracked.rev_index.end(), list[i]);
      if (it == tracked.rev_index.end()) continue;
      const size_t k = static_cast<size_t>(it - tracked.rev_index.begin());
      o.x.insert(o.x.end(), tracked.record.x.begin() + k * S, tracked.record.x.begin() + (k + 1) * S);
      o.y.insert(o.y.end(), tracked.record.y.begin() + k * S, tracked.record.y.begin() + (k + 1) * S);
      o.rpm.push_back(tracked.record.rpm[k]);
    }
    out->measured_orbits.push_back(std::move(o));
  }
  return true;
}

}  // namespace

namespace {

// The record's state at the mark of revolution `rev` of the replay's (smoothed) marks: the
// periodic estimate where the motion there is settled, else the local one; minus the runout
// (value at every mark, theta = 2 pi n; its rate, given at the first mark, scales with the
// speed).
bool EstimateAtMark(const RawRecord& raw, double probe_angle_x_deg, double probe_angle_y_deg,
                    const std::vector<double>& marks, int rev, const InitialState* runout,
                    const FitSweep& sweep, bool smooth_only, InitialState* out,
                    std::string* error) {
  const int K = PeriodicStateOptions{}.revs;
  const std::vector<double> from(marks.begin() + rev,
                                 marks.begin() + std::min<size_t>(marks.size(), rev + K + 1));
  PeriodicStateOptions po;
  po.local.stop_y_m = sweep.clearance_m;  // the windows keep clear of contacts
  StateEstimate e;
  std::string not_periodic;
  const bool periodic = EstimatePeriodicState(raw, from, probe_angle_x_deg, probe_angle_y_deg,
                                              sweep.noise_m, po, &e, &not_periodic);
  if (!periodic && !EstimateState(raw, from[0], from[1] - from[0], probe_angle_x_deg,
                                  probe_angle_y_deg, sweep.noise_m, po.local, &e, error)) {
    return false;
  }
  // A contact on both sides of the mark biases the state beyond its standard errors (on
  // calibration task 10's rubbing bins, 30-90 of them in velocity): better no node there.
  if (smooth_only && e.touches_stop) {
    *error = "the shaft is at the stop on both sides of revolution " + std::to_string(rev) +
             "'s mark";
    return false;
  }
  const std::vector<double>& m = sweep.rev_start_s;
  const double rate = (m[1] - m[0]) / (m[rev + 1] - m[rev]);  // omega here / omega at mark 0
  InitialState s;
  s.t_s = from[0];
  s.periodic = periodic;
  s.x_m = e.x_m - (runout ? runout->x_m : 0.0);
  s.y_m = e.y_m - (runout ? runout->y_m : 0.0);
  s.vx_m_per_s = e.vx_m_per_s - (runout ? runout->vx_m_per_s * rate : 0.0);
  s.vy_m_per_s = e.vy_m_per_s - (runout ? runout->vy_m_per_s * rate : 0.0);
  s.sigma_position_m = e.sigma_position_m;
  s.sigma_velocity_m_per_s = e.sigma_velocity_m_per_s;
  *out = s;
  return true;
}

}  // namespace

bool EstimateInitialState(const RawRecord& raw, double probe_angle_x_deg, double probe_angle_y_deg,
                          int smooth_marks_revs, const InitialState* runout, FitSweep* sweep,
                          std::string* error) {
  sweep->initial_state.reset();
  if (sweep->rev_start_s.size() < 2) {
    *error = "no keyphasor revolution";
    return false;
  }
  // The replay's t = 0 and angles are the marks after smoothing (SimulateSweep). A record that
  // starts settled gets the precise periodic estimate; any other the local one.
  const std::vector<double> marks = SmoothMarks(sweep->rev_start_s, smooth_marks_revs);
  InitialState s;
  if (!EstimateAtMark(raw, probe_angle_x_deg, probe_angle_y_deg, marks, 0, runout, *sweep, false, &s,
                      error)) {
    return false;
  }
  sweep->initial_state = s;
  sweep->initial_state_note.clear();
  return true;
}

void EstimateShootingNodes(const RawRecord& raw, double probe_angle_x_deg,
                           double probe_angle_y_deg, int smooth_marks_revs, int lead_revs,
                           const InitialState* runout, FitSweep* sweep) {
  sweep->shooting.assign(sweep->bins.size(), FitSweep::ShootingNode{});
  sweep->shooting_note.clear();
  if (sweep->rev_start_s.size() < 2) return;
  const std::vector<double> marks = SmoothMarks(sweep->rev_start_s, smooth_marks_revs);
  int missing = 0;
  std::string why;
  for (size_t b = 0; b < sweep->bins.size(); ++b) {
    FitSweep::ShootingNode& node = sweep->shooting[b];
    node.rev = std::max(0, sweep->bins[b].front() - lead_revs);
    InitialState s;
    if (EstimateAtMark(raw, probe_angle_x_deg, probe_angle_y_deg, marks, node.rev, runout,
                       *sweep, true, &s, &why)) {
      node.state = s;
    } else {
      ++missing;
    }
  }
  if (missing > 0) {
    sweep->shooting_note = std::to_string(missing) + " of " + std::to_string(sweep->bins.size()) +
                           " bins have no measured state (" + why +
                           "): their replay runs on from the bin before";
  }
}

bool FitSweepFromStore(const Sweep& sweep, const std::string& file, const FitConfig& config,
                       FitSweep* out, std::string* error) {
  const SweepInfo& in = sweep.info;
  const std::string where = file + ": sweep '" + in.name + "'";
  auto fail = [&](const std::string& m) {
    *error = where + ": " + m;
    return false;
  };
  *out = FitSweep{};
  out->file = file;
  out->name = in.name;
  out->synthetic = in.synthetic;
  out->clearance_m = in.clearance_m;
  out->down = in.direction == SweepDirection::kDown;
  out->rig_m_kg = in.rig_m_kg;
  out->rig_c_kg_per_s = in.rig_c_kg_per_s;
  out->rig_k_N_per_m = in.rig_k_N_per_m;
  out->samples_per_rev = in.samples_per_rev > 0 ? in.samples_per_rev : 128;
  out->bin_rpm = in.bin_rpm;
  out->noise_m = in.noise_estimate_m;
  out->rev_start_s = sweep.revolution_start_s;
  if (out->rev_start_s.size() < 2) {
    return fail("no keyphasor revolutions (revolutions/start_s): the fit replays the recorded "
                "revolutions, so it needs a sweep imported or made by `rubid synth`");
  }
  std::string why;
  if (config.forward.marks == MarkSource::kSpline) {
    if (!sweep.angle_start_s.empty()) {
      out->rev_start_s = sweep.angle_start_s;
    } else {  // a store from before the estimate: made now from the detected marks
      ShaftAngle angle;
      if (!EstimateShaftAngle(sweep.revolution_start_s,
                              DetectedMarks(sweep.revolution_start_s, sweep.revolution_used),
                              ShaftAngleOptions(), &angle, &why)) {
        return fail(why + " (simulation.marks = \"local-quadratic\" or \"detected\" does without)");
      }
      out->rev_start_s = angle.start_s;
    }
  }
  if (!FeaturesFromTable(sweep.reduced, &out->measured, &why)) return fail(why);
  const ReducedColumn* first = sweep.reduced.Find("first_rev");
  const ReducedColumn* count = sweep.reduced.Find("bin_revs");
  if (first && count) {
    for (size_t b = 0; b < first->values.size(); ++b) {
      const int f = static_cast<int>(std::lround(first->values[b]));
      const int n = static_cast<int>(std::lround(count->values[b]));
      std::vector<int> revs(n);
      for (int i = 0; i < n; ++i) revs[i] = f + i;
      out->bins.push_back(std::move(revs));
    }
  } else {
    // Older stores: bin the way the reduction did, and check against its table.
    BinningOptions bo;
    bo.bin_rpm = in.bin_rpm > 0 ? in.bin_rpm : 10.0;
    bo.speed_smoothing_revs = config.speed_smoothing_revs;
    bo.min_revs_per_bin = config.min_revs_per_bin;
    bo.down = out->down;
    // The marks the reduction binned by (the detected ones in stores this old).
    out->bins = BinLikeReduction(sweep.angle_start_s.empty() ? sweep.revolution_start_s
                                                             : sweep.angle_start_s,
                                 sweep.revolution_used, bo);
    if (out->bins.size() != out->measured.size()) {
      return fail("the reduced table has " + std::to_string(out->measured.size()) +
                  " bins but binning its revolutions gives " + std::to_string(out->bins.size()) +
                  " (no first_rev/bin_revs columns; re-import the record)");
    }
  }
  // n_revs counts the revolutions of the DFT: the largest multiple of 6 (all below 6).
  for (size_t b = 0; b < out->bins.size() && b < out->measured.size(); ++b) {
    const int n = static_cast<int>(out->bins[b].size()), dft = n >= 6 ? n / 6 * 6 : n;
    if (dft != out->measured[b].n_revs) {
      return fail("bin " + std::to_string(b) + " (" + std::to_string(out->measured[b].speed_rpm) +
                  " rpm): " + std::to_string(n) + " revolutions do not match n_revs = " +
                  std::to_string(out->measured[b].n_revs));
    }
  }
  if (!out->IsValid(&why)) return fail(why);
  out->orbit_bins = DefaultOrbitBins(*out);
  if (sweep.full_spectrum && sweep.full_spectrum->rows() == out->measured.size()) {
    const FullSpectrumTable& t = *sweep.full_spectrum;
    for (std::size_t b = 0; b < t.rows(); ++b) {
      FullSpectrum f;
      f.speed_rpm = out->measured[b].speed_rpm;
      f.n_revs = t.n_revs[b];
      f.order = t.order;
      for (std::size_t k = 0; k < t.order.size(); ++k) f.amp_pp.push_back(t.At(b, k) * 1e-6);
      out->measured_spectra.push_back(std::move(f));
    }
  }
  if (sweep.raw_samples > 0) {
    if (!FromRaw(sweep, file, config, out, &why)) return fail("raw channels: " + why);
  } else {
    out->initial_state_note = "no measured start (the store has no raw channels)";
    if (config.forward.shooting != Shooting::kOff) {
      out->shooting_note = "no shooting (the store has no raw channels): replayed continuously";
    }
  }
  return true;
}

bool LoadFitData(const FitConfig& config, std::vector<FitSweep>* fitted,
                 std::vector<FitSweep>* heldout, std::string* error) {
  fitted->clear();
  heldout->clear();
  std::vector<std::string> paths;
  if (!ExpandDataPaths(config, &paths, error)) return false;
  std::vector<FitSweep> all;
  std::set<std::string> names;
  for (const std::string& path : paths) {
    std::vector<Sweep> sweeps;
    if (!ReadStore(path, false, &sweeps, error)) return false;
    for (const Sweep& s : sweeps) {
      if (!names.insert(s.info.name).second) {
        *error = path + ": sweep '" + s.info.name + "' appears in more than one data file";
        return false;
      }
      const bool wanted = config.sweeps.empty() ||
                          std::count(config.sweeps.begin(), config.sweeps.end(), s.info.name) ||
                          std::count(config.heldout.begin(), config.heldout.end(), s.info.name);
      if (!wanted) continue;
      FitSweep f;
      if (!FitSweepFromStore(s, path, config, &f, error)) return false;
      if (!SelectBins(config.bins, &f, error)) return false;
      all.push_back(std::move(f));
    }
  }
  for (const std::vector<std::string>* list : {&config.sweeps, &config.heldout}) {
    for (const std::string& n : *list) {
      if (!names.count(n)) {
        std::string known;
        for (const std::string& k : names) known += (known.empty() ? "" : ", ") + k;
        *error = "sweep '" + n + "' (in " + (list == &config.sweeps ? "sweeps" : "heldout") +
                 ") is in none of the data files (sweeps there: " + known + ")";
        return false;
      }
    }
  }
  for (const auto& [n, choice] : config.bins.per_sweep) {
    if (!names.count(n)) {
      *error = "bins.sweeps." + n + " (or --speed-range/--exclude " + n +
               "=...): no sweep of that name in the data files";
      return false;
    }
  }
  for (FitSweep& f : all) {
    const bool held = std::count(config.heldout.begin(), config.heldout.end(), f.name) > 0;
    (held ? heldout : fitted)->push_back(std::move(f));
  }
  if (fitted->empty()) {
    *error = "no sweep left to fit (every sweep of the data is held out)";
    return false;
  }
  return true;
}

}  // namespace rubid
