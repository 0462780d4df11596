#include "bench_common.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>

namespace rubid::bench {

Model SweepModel(double db_m) {
  Model m;
  m.law = ContactLaw::kPiecewiseLinear;
  m.Kc = 2000.0 * m.k;
  m.mu = 0.1;
  m.e = 36e-6;
  m.d = 1e-4;
  m.db = db_m;
  return m;
}

std::vector<double> UpDownSpeeds(double lo, double hi, double step_rpm) {
  std::vector<double> v;
  const int n = static_cast<int>(std::lround((hi - lo) / step_rpm));
  for (int i = 0; i <= n; ++i) v.push_back(lo + step_rpm * i);
  for (int i = n; i >= 0; --i) v.push_back(lo + step_rpm * i);
  return v;
}

Scenario SweepScenario(double db_m, bool full) {
  Scenario s;
  s.name = std::string(db_m > 0 ? "db=30um" : "db=0") + (full ? "/full" : "/quick");
  s.model = SweepModel(db_m);
  s.speeds_rpm = UpDownSpeeds(1000, 2200, full ? 10 : 100);
  return s;
}

Scenario DeadBandScenario(ContactLaw law, double db_m) {
  Scenario s;
  s.name = "deadband/" + std::string(LawName(law)) + "/db=" +
           std::to_string(static_cast<int>(std::lround(db_m * 1e6))) + "um";
  s.model = SweepModel(db_m);
  s.model.law = law;
  s.model.d = 2e-4;
  s.model.mu = 0.2;
  s.speeds_rpm = UpDownSpeeds(1200, 2000, 20);
  s.samples_per_rev = 512;
  return s;
}

State StartOf(const Scenario& s) {
  return LinearSteadyState(s.model, RpmToRadPerSec(s.speeds_rpm.front()), 0.0);
}

SimulationStatus RubidSweep(const Scenario& s, double rtol, std::vector<Features>* out,
                            SimulationStats* stats, bool closed_form, bool exact_peaks,
                            int taylor_order) {
  SweepOptions o;
  o.integrator.taylor_order = taylor_order;
  o.integrator.closed_form = closed_form;
  o.exact_peaks = exact_peaks;
  if (!closed_form) o.integrator.taylor = false;  // the reference: Dormand-Prince throughout
  o.settle_revs = s.settle_revs;
  o.measure_revs = s.measure_revs;
  o.samples_per_rev = s.samples_per_rev;
  o.integrator.rtol = rtol;
  Phase phase;
  phase.s = StartOf(s);
  phase.mode = ConsistentMode(s.model, SpeedProfile::Constant(s.speeds_rpm.front()), 0.0, phase.s);
  std::vector<SweepPoint> points;
  points.reserve(s.speeds_rpm.size());
  const SimulationStatus st = SteppedSweep(s.model, s.speeds_rpm, o, &phase, &points, stats);
  out->clear();
  for (const auto& p : points) out->push_back(p.features);
  return st;
}

double RelPkPkDiff(const Features& a, const Features& ref) {
  return std::max(std::abs(a.pp_x - ref.pp_x) / ref.pp_x, std::abs(a.pp_y - ref.pp_y) / ref.pp_y);
}

Reference MakeReference(std::vector<Features> tight, const std::vector<Features>& tighter) {
  Reference r;
  r.features = std::move(tight);
  r.trusted.resize(r.features.size());
  for (size_t i = 0; i < r.features.size(); ++i) {
    r.trusted[i] = i < tighter.size() && RelPkPkDiff(tighter[i], r.features[i]) <= kTrustRel;
  }
  return r;
}

const Reference& ReferenceSweep(const Scenario& s) {
  static std::map<std::string, Reference> cache;
  auto it = cache.find(s.name);
  if (it != cache.end()) return it->second;
  // Two independent paths: the numerical integrator at rtol 1e-12 is the reference, trusted
  // where the closed form (exact between events) agrees with it — at a non-periodic speed
  // rounding alone picks the attractor.
  std::vector<Features> tight, tighter;
  SimulationStatus st = RubidSweep(s, kReferenceRtol, &tight, nullptr, /*closed_form=*/false);
  if (st.ok) st = RubidSweep(s, kReferenceRtol / 10, &tighter, nullptr, /*closed_form=*/true);
  if (!st.ok) throw std::runtime_error("reference sweep " + s.name + ": " + st.message);
  return cache.emplace(s.name, MakeReference(std::move(tight), tighter)).first->second;
}

PkPkError ComparePkPk(const std::vector<Features>& got, const Reference& ref) {
  PkPkError e;
  if (got.size() != ref.features.size()) {
    e.max_rel = INFINITY;
    return e;
  }
  std::vector<double> rel;
  for (size_t i = 0; i < got.size(); ++i) {
    if (!ref.trusted[i]) {
      ++e.untrusted;
      continue;
    }
    const double r = RelPkPkDiff(got[i], ref.features[i]);
    if (!(r <= e.max_rel)) {  // also catches NaN
      e.max_rel = r;
      e.worst_index = static_cast<int>(i);
    }
    if (!(r <= 1e-3)) ++e.flips;
    rel.push_back(r);
  }
  e.compared = static_cast<int>(rel.size());
  if (!rel.empty()) {
    std::nth_element(rel.begin(), rel.begin() + rel.size() / 2, rel.end());
    e.median_rel = rel[rel.size() / 2];
  }
  return e;
}

Phase SettledPhase(const Model& model, double rpm, int revs) {
  static std::map<std::pair<double, double>, Phase> cache;
  const auto key = std::make_pair(model.db, rpm);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  // Near the critical speed the rotor has several attractors (from the linear steady state at
  // 1600 rpm it settles on a period-3 motion); the up-sweep's branch is period 1 with one contact
  // a revolution, so that every revolution costs the same.
  Scenario s = SweepScenario(model.db, true);
  s.model = model;
  s.speeds_rpm.clear();
  for (double v = 1000; v <= rpm + 1e-9; v += 10) s.speeds_rpm.push_back(v);
  SweepOptions o;
  o.integrator.rtol = kReferenceRtol;
  o.measure_revs = 1;
  Phase phase;
  phase.s = StartOf(s);
  phase.mode = ConsistentMode(model, SpeedProfile::Constant(s.speeds_rpm.front()), 0.0, phase.s);
  std::vector<SweepPoint> points;
  SimulationStatus st = SteppedSweep(model, s.speeds_rpm, o, &phase, &points);
  std::vector<Sample>* no_samples = nullptr;
  phase.t = 0.0;
  if (st.ok) {
    st = Advance(model, SpeedProfile::Constant(rpm), o.integrator, &phase, revs * 60.0 / rpm, {},
                 no_samples);
  }
  if (!st.ok) throw std::runtime_error("settling at " + std::to_string(rpm) + " rpm: " + st.message);
  phase.t = 0.0;  // a whole number of revolutions: a keyphasor mark
  phase.h = 0.0;  // the step belongs to the tolerance it was taken at
  return cache.emplace(key, phase).first->second;
}

Tolerances BaselineTolerances(const std::string& name) {
  // Chosen with --rubid_calibrate on the quick sweeps (docs/performance.md): the loosest rtol of
  // 1e-9 ... 1e-12 whose median pk-pk error is no larger than rubid's at rtol 1e-9 and whose
  // max is within 10x of rubid's, at db = 0 and 30 um (BDF misses rubid's median at db = 0
  // even at 1e-12: it runs at that, its tightest).
  Tolerances t;
  if (name.rfind("gsl_rk8pd", 0) == 0) {
    t.rtol = 1e-10;
    t.max_step_revs = 1.0 / 64;  // quintic Hermite samples: longer steps cap the error at ~1e-9
  } else if (name == "cvode_adams" || name == "cvode_adams_newton") {
    t.rtol = 1e-11;
  } else if (name == "cvode_bdf") {
    t.rtol = 1e-12;
  }
  return t;
}

const std::vector<BaselineConfig>& Baselines() {
  static const std::vector<BaselineConfig> all = [] {
    std::vector<BaselineConfig> v;
    v.push_back({"rk4", [] { return MakeRk4(2000); }});
    v.push_back({"gsl_rk8pd", [] {
                   return MakeGslRk8pd(BaselineTolerances("gsl_rk8pd"), RootMethod::kBrent);
                 }});
    v.push_back({"gsl_rk8pd_bisect", [] {
                   return MakeGslRk8pd(BaselineTolerances("gsl_rk8pd"), RootMethod::kBisection);
                 }});
    v.push_back({"cvode_adams", [] {
                   return MakeCvode(BaselineTolerances("cvode_adams"), CvodeMethod::kAdamsFixedPoint);
                 }});
    v.push_back({"cvode_adams_newton", [] {
                   return MakeCvode(BaselineTolerances("cvode_adams_newton"), CvodeMethod::kAdamsNewton);
                 }});
    v.push_back({"cvode_bdf", [] {
                   return MakeCvode(BaselineTolerances("cvode_bdf"), CvodeMethod::kBdfNewton);
                 }});
    return v;
  }();
  return all;
}

const BaselineConfig* FindBaseline(const std::string& name) {
  for (const auto& b : Baselines()) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

const std::string& AgreementError(const std::string& baseline, double db_m) {
  static std::map<std::pair<std::string, double>, std::string> cache;
  const auto key = std::make_pair(baseline, db_m);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  std::string why;
  const double rpm = 1600;
  const int settle = 10, measure = 10, spr = 128;
  const Model model = SweepModel(db_m);
  const Phase start = SettledPhase(model, rpm);
  // rubid at its sweep tolerance.
  Phase phase = start;
  IntegratorOptions o;
  o.rtol = kRubidRtol;
  const SpeedProfile profile = SpeedProfile::Constant(rpm);
  std::vector<Sample>* no_samples = nullptr;
  SimulationStatus st = Advance(model, profile, o, &phase, settle * 60.0 / rpm, {}, no_samples);
  SynchronousRecord rec;
  if (st.ok) st = SampleRevolutions(model, profile, o, &phase, settle, measure, spr, &rec);
  const BaselineConfig* cfg = FindBaseline(baseline);
  if (!st.ok) {
    why = "rubid failed: " + st.message;
  } else if (!cfg) {
    why = "unknown baseline " + baseline;
  } else {
    const Features mine = ExtractFeatures(rec, FeatureOptions{});
    double u[4] = {start.s.x, start.s.y, start.s.vx, start.s.vy};
    SynchronousRecord brec;
    HoldStats hs;
    const HoldStatus bst = cfg->make()->Hold(model, rpm, settle, measure, spr, u, &brec, &hs);
    if (!bst.ok) {
      why = bst.message;
    } else {
      const Features theirs = ExtractFeatures(brec, FeatureOptions{});
      const double ex = std::abs(theirs.pp_x - mine.pp_x) / mine.pp_x;
      const double ey = std::abs(theirs.pp_y - mine.pp_y) / mine.pp_y;
      if (!(ex <= 1e-3 && ey <= 1e-3)) {
        std::ostringstream os;
        os.precision(8);
        os << baseline << " disagrees with rubid at " << rpm << " rpm, db = " << db_m * 1e6
           << " um: pp_x " << theirs.pp_x * 1e6 << " vs " << mine.pp_x * 1e6 << " um, pp_y "
           << theirs.pp_y * 1e6 << " vs " << mine.pp_y * 1e6 << " um (limit 1e-3 relative)";
        why = os.str();
      }
    }
  }
  return cache.emplace(key, why).first->second;
}

}  // namespace rubid::bench
