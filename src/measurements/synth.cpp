#include "rubid/measurements/synth.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <random>

#include "rubid/simulate/speed_profile.h"
#include "rubid/simulate/sweep.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

// Notch depth (0..1) at a fraction f of the revolution after the mark, f in [-0.5, 0.5):
// linear edges of width w centred on f = 0 and f = width, flat in between.
double NotchLevel(double f, double width, double w) {
  if (f < -0.5 * w || f > width + 0.5 * w) return 0.0;
  if (f < 0.5 * w) return (f + 0.5 * w) / w;
  if (f <= width - 0.5 * w) return 1.0;
  return (width + 0.5 * w - f) / w;
}

std::string UnitSuffix(std::string_view unit) {
  if (unit == "-") return "";
  std::string s = "_";
  for (char c : unit) {
    if (c == '/') s += "_per_";
    else s += c;
  }
  return s;
}

}  // namespace

bool SynthOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) { *why = m; return false; };
  if (!model.IsValid(why)) return false;
  if (!(from_rpm > 0.0 && to_rpm > 0.0 && from_rpm != to_rpm && from_rpm <= 60000.0 && to_rpm <= 60000.0))
    return fail("--from and --to must be different speeds in (0, 60000] rpm");
  if (!(rate_rpm_per_s > 0.0 && rate_rpm_per_s <= 10000.0))
    return fail("--rate must be in (0, 10000] rpm/s");
  if (!(sample_rate_hz > 0.0 && sample_rate_hz <= 1e6)) return fail("--sample-rate must be in (0, 1e6] Hz");
  const double max_rpm = std::max(from_rpm, to_rpm);
  if (sample_rate_hz * 60.0 / max_rpm < 16.0)
    return fail("--sample-rate " + std::to_string(sample_rate_hz) + " Hz gives fewer than 16 samples " +
                "per revolution at " + std::to_string(max_rpm) + " rpm");
  if (!(noise_m >= 0.0 && noise_m < 1e-3)) return fail("--noise must be in [0, 1 mm)");
  if (!(keyphasor_noise_V >= 0.0 && keyphasor_noise_V < 0.1 * pulse_V))
    return fail("keyphasor noise must be below a tenth of the notch depth");
  if (!(pulse_V > 0.0)) return fail("notch depth must be > 0 V");
  if (!(edge_width_rev > 0.0 && pulse_width_rev > edge_width_rev && pulse_width_rev < 0.25))
    return fail("notch width must exceed its edge width and stay below a quarter revolution");
  const double s = std::sin((probe_angle_y_deg - probe_angle_x_deg) * kPi / 180.0);
  if (std::fabs(s) < 0.1) return fail("probe angles are (nearly) parallel");
  if (settle_revs < 0) return fail("settle revolutions must be >= 0");
  if (!(chunk_s > 0.0)) return fail("chunk_s must be > 0");
  return integrator.IsValid(why);
}

bool SynthesizeRecord(const SynthOptions& o, RawRecord* record, SimulationStats* stats,
                      std::string* error) {
  if (!o.IsValid(error)) return false;
  const double lo = std::min(o.from_rpm, o.to_rpm), hi = std::max(o.from_rpm, o.to_rpm);
  const bool up = o.direction == SweepDirection::kUp;
  const double duration = (hi - lo) / o.rate_rpm_per_s;
  const SpeedProfile profile =
      SpeedProfile::Ramp(up ? lo : hi, up ? o.rate_rpm_per_s : -o.rate_rpm_per_s, duration);

  // Start: the Jeffcott steady state at the start speed, settled (contact included) there, so
  // that the run begins on the attractor a slow real run-up would be on; t = 0 at a mark.
  Phase phase;
  SimulationStatus st = Settle(o.model, up ? lo : hi, StartState::kLinear, o.settle_revs,
                               o.integrator, &phase, stats);
  if (!st.ok) {
    *error = "settling at the start speed: " + st.message;
    return false;
  }

  *record = RawRecord();
  record->source = "rubid synth";
  record->reference = SpeedReference::kKeyphasor;
  const auto n = static_cast<std::size_t>(std::floor(duration * o.sample_rate_hz)) + 1;
  record->time_s.reserve(n);
  record->x_m.reserve(n);
  record->y_m.reserve(n);
  record->keyphasor_V.reserve(n);
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double ax = o.probe_angle_x_deg * kPi / 180.0, ay = o.probe_angle_y_deg * kPi / 180.0;
  std::vector<double> times;
  std::vector<SampleT<double>> samples;
  std::size_t next = 0;
  // The first sample at t = 0 is the settled state itself; Advance samples (t, t_end].
  auto emit = [&](double t, double theta, double x, double y) {
    record->time_s.push_back(t);
    record->x_m.push_back(static_cast<float>(x * std::cos(ax) + y * std::sin(ax) + o.noise_m * gauss(rng)));
    record->y_m.push_back(static_cast<float>(x * std::cos(ay) + y * std::sin(ay) + o.noise_m * gauss(rng)));
    double f = theta / (2.0 * kPi);
    f -= std::floor(f);
    if (f >= 0.5) f -= 1.0;
    const double level = NotchLevel(f, o.pulse_width_rev, o.edge_width_rev);
    record->keyphasor_V.push_back(
        static_cast<float>(-o.pulse_V * level + o.keyphasor_noise_V * gauss(rng)));
  };
  emit(0.0, 0.0, phase.s.x, phase.s.y);
  next = 1;
  while (next < n) {
    const double t_end = std::min(duration, phase.t + o.chunk_s);
    times.clear();
    while (next < n && next / o.sample_rate_hz <= t_end) times.push_back(next++ / o.sample_rate_hz);
    samples.clear();
    st = Advance(o.model, profile, o.integrator, &phase, t_end, times, &samples, stats);
    if (!st.ok) {
      *error = st.message;
      return false;
    }
    for (const SampleT<double>& s : samples) emit(s.t, s.theta, s.x, s.y);
    if (t_end >= duration) break;
  }
  return true;
}

std::vector<NamedValue> SynthesisAttributes(const SynthOptions& o) {
  std::vector<NamedValue> v;
  v.push_back({"generator", std::string("rubid synth ") + RUBID_VERSION});
  v.push_back({"law", std::string(LawName(o.model.law))});
  Model m = o.model;
  for (const std::string& name : ParameterNames()) {
    if (!LawHasParameter(m.law, name)) continue;
    v.push_back({name + UnitSuffix(ParameterUnit(name)), *FindParameter(m, name)});
  }
  if (m.law == ContactLaw::kRebound) {
    v.push_back({"rebound_friction", std::int64_t{m.rebound_friction ? 1 : 0}});
    v.push_back({"stick_velocity_m_per_s", m.stick_velocity});
  }
  v.push_back({"from_rpm", o.direction == SweepDirection::kUp ? std::min(o.from_rpm, o.to_rpm)
                                                              : std::max(o.from_rpm, o.to_rpm)});
  v.push_back({"to_rpm", o.direction == SweepDirection::kUp ? std::max(o.from_rpm, o.to_rpm)
                                                            : std::min(o.from_rpm, o.to_rpm)});
  v.push_back({"rate_rpm_per_s", o.rate_rpm_per_s});
  v.push_back({"start", std::string("linear steady state at the start speed, then settled")});
  v.push_back({"settle_revs", std::int64_t{o.settle_revs}});
  v.push_back({"sample_rate_Hz", o.sample_rate_hz});
  v.push_back({"noise_m", o.noise_m});
  v.push_back({"noise_model", std::string("Gaussian, independent per sample and probe")});
  v.push_back({"keyphasor_noise_V", o.keyphasor_noise_V});
  v.push_back({"keyphasor_notch_V", o.pulse_V});
  v.push_back({"keyphasor_notch_width_rev", o.pulse_width_rev});
  v.push_back({"seed", static_cast<std::int64_t>(o.seed)});
  v.push_back({"rng", std::string("std::mt19937_64")});
  v.push_back({"integrator_rtol", o.integrator.rtol});
  return v;
}

bool WriteRawCsv(const RawRecord& r, const std::string& path, std::string* error) {
  const bool kp = r.reference == SpeedReference::kKeyphasor;
  return WriteFileAtomic(
      path,
      [&](std::ostream& os) {
        os << "time_s,x_um,y_um," << (kp ? "keyphasor_V" : "speed_rpm") << "\n";
        char line[128];
        for (std::size_t i = 0; i < r.size() && os; ++i) {
          const int n = std::snprintf(line, sizeof line, "%.9g,%.7g,%.7g,%.5g\n", r.time_s[i],
                                      r.x_m[i] * 1e6, r.y_m[i] * 1e6,
                                      kp ? r.keyphasor_V[i] : r.speed_rpm[i]);
          os.write(line, n);
        }
      },
      error);
}

}  // namespace rubid
