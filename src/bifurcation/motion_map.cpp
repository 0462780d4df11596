#include "rubid/bifurcation/motion_map.h"

#include <ceres/jet.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <thread>

#include "rubid/simulate/simulate_impl.h"
#include "rubid/util/format.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

using Jet4 = ceres::Jet<double, 4>;

bool Refuse(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

// Contact events (not the dead band's) logged after t_from: the measured revolutions of a hold.
long ContactEventsAfter(const SimulationStats& stats, double t_from) {
  long n = 0;
  for (const auto& ev : stats.log) {
    if (ev.t > t_from && ev.kind != static_cast<int>(EventKind::kDeadband)) ++n;
  }
  return n;
}

// One hold, exactly as SteppedSweep runs it (it is SteppedSweep over one speed, the phase
// carried), with the event log on to tell the measured revolutions' contacts.
SimulationStatus RunHold(const Model& model, double rpm, const SweepOptions& sweep, Phase* phase,
                         SweepPoint* point, MotionCell* cell) {
  SweepOptions o = sweep;
  o.keep_records = false;
  o.progress = nullptr;
  o.integrator.record_events = true;
  SimulationStats stats;
  std::vector<SweepPoint> points;
  const SimulationStatus st = SteppedSweep(model, {rpm}, o, phase, &points, &stats);
  if (!st.ok) return st;
  *point = points.front();
  cell->speed_rpm = rpm;
  cell->pp_x = point->features.pp_x;
  cell->pp_y = point->features.pp_y;
  cell->period = point->features.period;
  cell->contact_events = ContactEventsAfter(stats, o.settle_revs * 60.0 / rpm);
  return st;
}

// Spectral radius of a Jacobian.
double LargestAbsEigenvalue(const Eigen::Matrix4d& j) {
  const Eigen::EigenSolver<Eigen::Matrix4d> es(j, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

// Classifies a settled hold (phase at the end of its measured revolutions; a copy is advanced).
void Classify(const Model& model, const MotionMapOptions& o, Phase phase, MotionCell* cell) {
  const bool rubbing = cell->contact_events > 0 || phase.mode.contact || phase.mode.stuck;
  SimulationStatus st;
  if (cell->period > 0) {
    // A repeating section is a periodic orbit: its Floquet multipliers give the exponent exactly.
    Eigen::Matrix4d j;
    st = SectionMapJacobian(model, cell->speed_rpm, cell->period, o.sweep.integrator, &phase, &j);
    cell->lle_per_rev = st.ok ? std::log(LargestAbsEigenvalue(j)) / cell->period : NAN;
  } else {
    // Clearly chaotic (+0.2 and more measured) or clearly contracting cells need no 200
    // revolutions to be told apart from the +-0.02 band.
    LyapunovEarlyStop stop;
    stop.min_revs = o.lle_early_revs;
    stop.below = -o.lle_early_factor * o.quasi_lle_per_rev;
    stop.above = o.lle_early_factor * o.chaotic_lle_per_rev;
    st = LargestLyapunovPerRev(model, cell->speed_rpm, o.lle_revs, o.lle_transient_revs,
                               o.sweep.integrator, &phase, &cell->lle_per_rev, stop);
    if (!st.ok) cell->lle_per_rev = NAN;
  }
  if (!rubbing) {
    cell->motion = MotionType::kNoContact;
  } else if (cell->period > 0) {
    cell->motion = MotionType::kPeriodic;
  } else if (!st.ok) {
    cell->motion = MotionType::kFailed;
    cell->message = "Lyapunov exponent at " + FormatG(cell->speed_rpm) + " rpm: " + st.message;
  } else if (cell->lle_per_rev > o.chaotic_lle_per_rev) {
    cell->motion = MotionType::kChaotic;
  } else if (cell->lle_per_rev >= -o.quasi_lle_per_rev) {
    cell->motion = MotionType::kQuasiPeriodic;
  } else {
    cell->motion = MotionType::kNotSettled;
  }
}

// The model and speed of a column's hold at row i of the swept axis.
struct Hold {
  Model model;
  double rpm;
};
Hold HoldAt(const Model& column, const MotionMapOptions& o, const MotionMap& map, size_t i) {
  if (map.SweptIsSpeed()) return {column, map.swept_values[i]};
  Hold h{column, map.fixed_rpm};
  *FindParameter(h.model, o.swept) = map.swept_values[i];
  return h;
}

std::string RowText(const MotionMap& map, size_t i) {
  return map.SweptIsSpeed() ? FormatG(map.swept_values[i]) + " rpm"
                            : map.swept + " = " + FormatG(map.swept_values[i]);
}

// One direction of a column: cells[k] for rows[k] in sweep order, the phase carried from hold to
// hold (a stepped sweep in speed or in the swept parameter). After a failure the rest of the
// direction is not run (its start state is gone). Returns whether every hold ran.
bool RunDirection(const Model& column, const MotionMapOptions& o, const MotionMap& map,
                  const std::vector<size_t>& rows, Phase* phase, std::vector<MotionCell*>& cells) {
  for (size_t k = 0; k < rows.size(); ++k) {
    const Hold h = HoldAt(column, o, map, rows[k]);
    SweepPoint point;
    MotionCell& cell = *cells[k];
    cell = MotionCell{};
    cell.speed_rpm = h.rpm;
    SimulationStatus st;
    try {
      st = RunHold(h.model, h.rpm, o.sweep, phase, &point, &cell);
    } catch (const std::exception& e) {
      st = {false, e.what()};
    }
    if (!st.ok) {
      cell.motion = MotionType::kFailed;
      cell.message = st.message;
      for (size_t j = k + 1; j < rows.size(); ++j) {
        *cells[j] = MotionCell{};
        cells[j]->speed_rpm = HoldAt(column, o, map, rows[j]).rpm;
        cells[j]->message = "not run: this direction's sweep failed at " + RowText(map, rows[k]);
      }
      return false;
    }
    Classify(h.model, o, *phase, &cell);
  }
  return true;
}

// A column: the up sweep from rest at the lowest row, then the down sweep from the top's
// settled state (from rest at the top if the up sweep failed).
void RunColumn(const Model& base, const MotionMapOptions& o, size_t index, MotionMap* map) {
  Model column = base;
  *FindParameter(column, o.parameter) = map->values[index];
  const size_t ns = map->swept_values.size();
  std::vector<MotionCell*> up, down;
  std::vector<size_t> rows_up, rows_down;
  for (size_t s = 0; s < ns; ++s) {
    up.push_back(&map->up[index * ns + s]);
    rows_up.push_back(s);
  }
  for (size_t s = ns; s-- > 0;) {
    down.push_back(&map->down[index * ns + s]);
    rows_down.push_back(s);
  }
  Phase phase;
  const Hold first = HoldAt(column, o, *map, 0);
  SimulationStatus st = Settle(first.model, first.rpm, StartState::kRest, 0, o.sweep.integrator, &phase);
  bool ok = st.ok && RunDirection(column, o, *map, rows_up, &phase, up);
  if (!st.ok) {
    for (MotionCell* c : up) c->message = st.message;
  }
  if (!ok) {
    const Hold top = HoldAt(column, o, *map, ns - 1);
    phase = Phase{};
    st = Settle(top.model, top.rpm, StartState::kRest, 0, o.sweep.integrator, &phase);
  }
  RunDirection(column, o, *map, rows_down, &phase, down);
}

}  // namespace

bool MotionMapOptions::IsValid(std::string* why) const {
  auto known = [](const std::string& name) {
    return std::find(ParameterNames().begin(), ParameterNames().end(), name) != ParameterNames().end();
  };
  if (swept == "speed") {
    if (!(std::isfinite(from_rpm) && from_rpm > 0)) return Refuse(why, "from_rpm must be a finite speed > 0 rpm");
    if (!(std::isfinite(to_rpm) && to_rpm >= from_rpm)) return Refuse(why, "to_rpm must be finite and >= from_rpm");
    if (!(std::isfinite(step_rpm) && step_rpm > 0)) return Refuse(why, "step_rpm must be > 0 rpm");
    if ((to_rpm - from_rpm) / step_rpm > 1e5) return Refuse(why, "more than 100000 speeds");
  } else {
    if (!known(swept)) return Refuse(why, "swept '" + swept + "' is neither speed nor a model parameter");
    if (swept == parameter) return Refuse(why, "swept and parameter are both '" + swept + "'");
    if (!(std::isfinite(swept_from) && std::isfinite(swept_to) && swept_to >= swept_from))
      return Refuse(why, "swept_from, swept_to must be finite, swept_to >= swept_from");
    if (!(std::isfinite(swept_step) && swept_step > 0)) return Refuse(why, "swept_step must be > 0");
    if ((swept_to - swept_from) / swept_step > 1e5) return Refuse(why, "more than 100000 swept values");
    if (!(std::isfinite(fixed_rpm) && fixed_rpm > 0)) return Refuse(why, "fixed_rpm must be a finite speed > 0 rpm");
  }
  if (parameter.empty() || !known(parameter))
    return Refuse(why, "parameter '" + parameter + "' is not a model parameter");
  if (!(std::isfinite(param_from) && std::isfinite(param_to)))
    return Refuse(why, "param_from and param_to must be finite");
  if (param_count < 1 || param_count > 100000) return Refuse(why, "param_count must be in [1, 100000]");
  if (lle_revs < 1) return Refuse(why, "lle_revs must be >= 1");
  if (lle_transient_revs < 0 || lle_transient_revs >= lle_revs)
    return Refuse(why, "lle_transient_revs must be in [0, lle_revs)");
  if (!(chaotic_lle_per_rev > 0) || !(quasi_lle_per_rev > 0) || quasi_lle_per_rev > chaotic_lle_per_rev)
    return Refuse(why, "thresholds must be > 0, with quasi_lle_per_rev <= chaotic_lle_per_rev");
  if (lle_early_revs < 0) return Refuse(why, "lle_early_revs must be >= 0");
  if (!(lle_early_factor >= 1)) return Refuse(why, "lle_early_factor must be >= 1");
  if (threads < 1) return Refuse(why, "threads must be >= 1");
  return sweep.IsValid(why);
}

std::string_view MotionCategory(MotionType type) {
  switch (type) {
    case MotionType::kNoContact: return "no-contact";
    case MotionType::kPeriodic: return "period-n";
    case MotionType::kQuasiPeriodic: return "quasi-periodic";
    case MotionType::kChaotic: return "chaotic";
    case MotionType::kNotSettled: return "not-settled";
    case MotionType::kFailed: return "failed";
  }
  return "failed";
}

std::string MotionName(MotionType type, int period) {
  if (type == MotionType::kPeriodic) return "period-" + std::to_string(period);
  return std::string(MotionCategory(type));
}

std::vector<double> MapSweptValues(const MotionMapOptions& o) {
  const bool speed = o.swept == "speed";
  const double from = speed ? o.from_rpm : o.swept_from, to = speed ? o.to_rpm : o.swept_to;
  const double step = speed ? o.step_rpm : o.swept_step;
  std::vector<double> v;
  const long n = static_cast<long>(std::floor((to - from) / step + 1e-9));
  for (long i = 0; i <= n; ++i) v.push_back(from + step * static_cast<double>(i));
  return v;
}

std::vector<double> MapValues(const MotionMapOptions& o) {
  std::vector<double> v;
  for (int i = 0; i < o.param_count; ++i) {
    v.push_back(o.param_count == 1 ? o.param_from
                                   : o.param_from + (o.param_to - o.param_from) * i / (o.param_count - 1));
  }
  return v;
}

bool ComputeMotionMap(const Model& model, const MotionMapOptions& options, MotionMap* map,
                      std::string* why) {
  if (!options.IsValid(why)) return false;
  std::string model_why;
  if (!model.IsValid(&model_why)) return Refuse(why, model_why);
  MotionMap out;
  out.parameter = options.parameter;
  out.swept = options.swept;
  out.swept_values = MapSweptValues(options);
  out.values = MapValues(options);
  out.fixed_rpm = out.SweptIsSpeed() ? 0.0 : options.fixed_rpm;
  for (double v : out.values) {
    Model m = model;
    *FindParameter(m, options.parameter) = v;
    if (!m.IsValid(&model_why)) return Refuse(why, options.parameter + " = " + FormatG(v) + ": " + model_why);
    if (out.SweptIsSpeed()) continue;
    for (double r : {out.swept_values.front(), out.swept_values.back()}) {
      *FindParameter(m, options.swept) = r;
      if (!m.IsValid(&model_why)) return Refuse(why, options.swept + " = " + FormatG(r) + ": " + model_why);
    }
  }
  out.up.resize(out.values.size() * out.swept_values.size());
  out.down.resize(out.up.size());
  // Columns are independent and each writes only its own cells: any thread count, same map.
  std::atomic<size_t> next{0};
  auto worker = [&]() {
    for (size_t i; (i = next++) < out.values.size();) RunColumn(model, options, i, &out);
  };
  const int n = std::max(1, std::min<int>(options.threads, static_cast<int>(out.values.size())));
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  *map = std::move(out);
  return true;
}

SimulationStatus SectionMapJacobian(const Model& model, double rpm, int n, const IntegratorOptions& options,
                                    Phase* phase, Eigen::Matrix4d* jacobian) {
  const ModelT<Jet4> mj = CastModel<Jet4>(model, [](double v) { return Jet4(v); });
  const SpeedProfile hold = SpeedProfile::Constant(rpm);
  PhaseT<Jet4> ph;
  ph.s = {Jet4(phase->s.x, 0), Jet4(phase->s.y, 1), Jet4(phase->s.vx, 2), Jet4(phase->s.vy, 3)};
  ph.mode = phase->mode;
  ph.h = phase->h;
  const std::vector<double> none;
  std::vector<SampleT<Jet4>>* no_samples = nullptr;
  const SimulationStatus st = Advance(mj, hold, options, &ph, n * 60.0 / rpm, none, no_samples);
  if (!st.ok) return st;
  const Jet4* p[4] = {&ph.s.x, &ph.s.y, &ph.s.vx, &ph.s.vy};
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 4; ++k) (*jacobian)(i, k) = p[i]->v[k];
  }
  phase->s = {ph.s.x.a, ph.s.y.a, ph.s.vx.a, ph.s.vy.a};
  phase->mode = ph.mode;
  phase->h = ph.h;
  phase->t = 0.0;
  return st;
}

SimulationStatus LargestLyapunovPerRev(const Model& model, double rpm, int revs, int transient_revs,
                                       const IntegratorOptions& options, Phase* phase, double* lle,
                                       const LyapunovEarlyStop& stop) {
  // Velocities as lengths (v / omega): the exponent does not depend on the norm, a finite
  // average does, and this one weighs position and velocity alike.
  const double w = RpmToRadPerSec(rpm);
  const Eigen::Vector4d scale(1.0, 1.0, 1.0 / w, 1.0 / w);
  Eigen::Vector4d u = Eigen::Vector4d::Constant(0.5);
  double sum = 0.0;
  *lle = NAN;
  for (int r = 0; r < revs; ++r) {
    Eigen::Matrix4d j;
    const SimulationStatus st = SectionMapJacobian(model, rpm, 1, options, phase, &j);
    if (!st.ok) return st;
    u = scale.asDiagonal() * (j * scale.cwiseInverse().asDiagonal() * u);
    const double grow = u.norm();
    if (!(grow > 0 && std::isfinite(grow))) return {false, "tangent vector vanished or overflowed"};
    u /= grow;
    if (r < transient_revs) continue;
    sum += std::log(grow);
    const int averaged = r + 1 - transient_revs;
    *lle = sum / averaged;
    if (stop.min_revs > 0 && averaged >= stop.min_revs && (*lle < stop.below || *lle > stop.above)) break;
  }
  return {};
}

}  // namespace rubid
