#include "rubid/simulate/synth.h"
#include "rubid/util/format.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <random>
#include <algorithm>

#include "rubid/model/speed_profile.h"
#include "rubid/simulate/sweep.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/units.h"
#include "rubid/version.h"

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

// An independent random stream for each artefact, so that switching one on leaves the others
// (and the default record's noise) as they were.
std::mt19937_64 Stream(std::uint64_t seed, std::uint32_t stream) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32), stream};
  return std::mt19937_64(seq);
}
constexpr std::uint32_t kDropStream = 1, kSpikeStream = 2, kRunoutStream = 3;

double FirstRpm(const SynthOptions& o) {
  return o.direction == SweepDirection::kUp ? std::min(o.from_rpm, o.to_rpm)
                                            : std::max(o.from_rpm, o.to_rpm);
}
double LastRpm(const SynthOptions& o) {
  return o.direction == SweepDirection::kUp ? std::max(o.from_rpm, o.to_rpm)
                                            : std::min(o.from_rpm, o.to_rpm);
}
double RampDuration(const SynthOptions& o) {
  return std::fabs(o.to_rpm - o.from_rpm) / o.rate_rpm_per_s;
}

// Hold at the first speed for the dwell, then the ramp; held at the last speed past its end.
SpeedProfile BuildProfile(const SynthOptions& o) {
  const double first = FirstRpm(o), last = LastRpm(o), ramp = RampDuration(o);
  if (o.dwell_s <= 0.0) return SpeedProfile::Ramp(first, last > first ? o.rate_rpm_per_s : -o.rate_rpm_per_s, ramp);
  return SpeedProfile::Table({0.0, o.dwell_s, o.dwell_s + ramp}, {first, first, last});
}

// The phase at t = 0 of the profile (a keyphasor mark, at the first speed).
bool StartPhase(const SynthOptions& o, Phase* phase, SimulationStats* stats, std::string* error) {
  const double rpm = FirstRpm(o);
  SimulationStatus st;
  if (o.start == SynthStart::kSettled) {
    // The run begins on the attractor a slow real run-up would be on.
    st = Settle(o.model, rpm, StartState::kLinear, o.settle_revs, o.integrator, phase, stats);
  } else {
    const SpeedProfile hold = SpeedProfile::Constant(rpm);
    *phase = Phase();
    if (o.start == SynthStart::kRub) {
      // On the stop, whirling forward (+x toward +y) at the shaft speed: inside the basin of the
      // rubbing branch where there is one.
      phase->s = State{0.0, o.model.d, -RpmToRadPerSec(rpm) * o.model.d, 0.0};
    }
    phase->mode = ConsistentMode(o.model, hold, 0.0, phase->s);
    if (o.start == SynthStart::kRub) {
      const std::vector<double> none;
      std::vector<SampleT<double>>* no_samples = nullptr;
      st = Advance(o.model, hold, o.integrator, phase, o.settle_revs * 60.0 / rpm, none,
                   no_samples, stats);
      phase->t = 0.0;  // a whole number of revolutions: theta = 0 mod 2 pi
    }
  }
  if (!st.ok) *error = "settling at the start speed: " + st.message;
  return st.ok;
}

// Which of M marks keep their pulse: round(fraction M) dropped at random, never the first or
// the last, never two in a row (a detector must see each gap as one missing pulse).
std::vector<std::uint8_t> ChoosePulses(std::size_t m, double fraction, std::uint64_t seed) {
  std::vector<std::uint8_t> pulse(m, 1);
  if (fraction <= 0.0 || m < 3) return pulse;
  std::vector<std::size_t> order;
  for (std::size_t i = 1; i + 1 < m; ++i) order.push_back(i);
  std::mt19937_64 rng = Stream(seed, kDropStream);
  std::shuffle(order.begin(), order.end(), rng);
  auto left = static_cast<std::size_t>(std::llround(fraction * static_cast<double>(m)));
  for (std::size_t i : order) {
    if (left == 0) break;
    if (!pulse[i - 1] || !pulse[i + 1]) continue;
    pulse[i] = 0;
    --left;
  }
  return pulse;
}

// Runout: a pattern R(phi) fixed on the shaft surface (phi a shaft angle); the probe at space
// angle a sees the surface point phi = a - theta. 1X and 2X dominate, as a bow and an
// electrical runout's ovality do; a little 3X and 4X; pk-pk scaled to the option.
struct Runout {
  double amp[4] = {0, 0, 0, 0}, phase[4] = {0, 0, 0, 0};
  double At(double phi) const {
    double r = 0.0;
    for (int h = 0; h < 4; ++h) r += amp[h] * std::cos((h + 1) * phi + phase[h]);
    return r;
  }
};
Runout MakeRunout(double pk_pk_m, std::uint64_t seed) {
  Runout r;
  if (pk_pk_m <= 0.0) return r;
  const double rel[4] = {1.0, 0.5, 0.2, 0.1};
  std::mt19937_64 rng = Stream(seed, kRunoutStream);
  std::uniform_real_distribution<double> u(0.0, 2.0 * kPi);
  for (int h = 0; h < 4; ++h) r.amp[h] = rel[h], r.phase[h] = u(rng);
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (int i = 0; i < 4096; ++i) {
    const double v = r.At(2.0 * kPi * i / 4096.0);
    lo = std::min(lo, v), hi = std::max(hi, v);
  }
  for (double& a : r.amp) a *= pk_pk_m / (hi - lo);
  return r;
}

// Turns simulated states into the record's channels: probe projections with runout and noise,
// the keyphasor (notch or TTL, dropped pulses flat). The noise is drawn x, y, keyphasor per
// sample, as it always was, so default records do not change.
class Channels {
 public:
  Channels(const SynthOptions& o, RawRecord* record, long first_mark,
           const std::vector<std::uint8_t>* pulse)
      : o_(o), record_(record), first_mark_(first_mark), pulse_(pulse), rng_(o.seed),
        runout_(MakeRunout(o.runout_m, o.seed)),
        ax_(o.probe_angle_x_deg * kPi / 180.0), ay_(o.probe_angle_y_deg * kPi / 180.0) {}

  void Put(double t, double theta, double x, double y) {
    record_->time_s.push_back(t);
    const double rx = o_.runout_m > 0.0 ? runout_.At(ax_ - theta) : 0.0;
    const double ry = o_.runout_m > 0.0 ? runout_.At(ay_ - theta) : 0.0;
    record_->x_m.push_back(static_cast<float>(x * std::cos(ax_) + y * std::sin(ax_) + o_.noise_m * gauss_(rng_) + rx));
    record_->y_m.push_back(static_cast<float>(x * std::cos(ay_) + y * std::sin(ay_) + o_.noise_m * gauss_(rng_) + ry));
    record_->keyphasor_V.push_back(static_cast<float>(Keyphasor(theta) + o_.keyphasor_noise_V * gauss_(rng_)));
  }

 private:
  bool Dropped(double rev) const {
    const long i = static_cast<long>(std::floor(rev)) - first_mark_;
    return i >= 0 && i < static_cast<long>(pulse_->size()) && !(*pulse_)[i];
  }
  double Keyphasor(double theta) const {
    const double rev = theta / (2.0 * kPi);
    if (o_.keyphasor == SynthKeyphasor::kTtl) {
      const bool high = rev - std::floor(rev) < o_.ttl_width_deg / 360.0;
      return high && !Dropped(rev) ? o_.ttl_high_V : 0.0;
    }
    double f = rev;
    f -= std::floor(f);
    if (f >= 0.5) f -= 1.0;
    const double level = NotchLevel(f, o_.pulse_width_rev, o_.edge_width_rev);
    return level > 0.0 && Dropped(rev + 0.5) ? 0.0 : -o_.pulse_V * level;
  }

  const SynthOptions& o_;
  RawRecord* record_;
  long first_mark_;
  const std::vector<std::uint8_t>* pulse_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  Runout runout_;
  double ax_, ay_;
};

// The record's span on the simulation's time axis, its sample count, and the marks inside it.
struct Plan {
  SpeedProfile profile;
  double t0 = 0.0, t_end = 0.0;  // simulation times of the first sample and of the end, s
  std::size_t samples = 0;
  long first_mark = 0;           // n of the first mark theta = 2 pi n in the record
  std::vector<double> marks;     // simulation times of the marks, s
  std::vector<std::uint8_t> pulse;
  double SampleTime(std::size_t k, double rate) const { return t0 + k / rate; }
};

Plan MakePlan(const SynthOptions& o) {
  Plan p;
  p.profile = BuildProfile(o);
  p.t0 = o.record_start_s;
  p.t_end = o.dwell_s + RampDuration(o);
  p.samples = static_cast<std::size_t>(std::floor((p.t_end - p.t0) * o.sample_rate_hz)) + 1;
  const double turns0 = p.profile.Theta(p.t0) / (2.0 * kPi);
  const double turns1 = p.profile.Theta(p.t_end) / (2.0 * kPi);
  p.first_mark = static_cast<long>(std::ceil(turns0 - 1e-12));
  for (long n = p.first_mark; n <= static_cast<long>(std::floor(turns1)); ++n) {
    const double t = n == 0 ? 0.0 : p.profile.TimeAtAngle(2.0 * kPi * n);
    if (t >= p.t0 && t <= p.t_end) p.marks.push_back(t);
  }
  p.pulse = ChoosePulses(p.marks.size(), o.drop_pulses, o.seed);
  return p;
}

// Random probe spikes: Poisson count over the record, uniform instants, one probe each, random
// sign, 1-3 samples; closer than 32 samples to the previous one: left out (isolated spikes).
void AddSpikes(const SynthOptions& o, RawRecord* record, std::vector<SynthSpike>* spikes) {
  spikes->clear();
  const std::size_t n = record->size();
  if (o.spike_rate_per_s <= 0.0 || n < 2) return;
  std::mt19937_64 rng = Stream(o.seed, kSpikeStream);
  std::poisson_distribution<long> count(o.spike_rate_per_s * (n - 1) / o.sample_rate_hz);
  std::uniform_int_distribution<std::size_t> where(0, n - 1);
  std::uniform_int_distribution<int> coin(0, 1), length(1, 3);
  std::vector<SynthSpike> drawn(count(rng));
  for (SynthSpike& s : drawn) {
    s.first_sample = where(rng);
    s.probe = coin(rng);
    s.height_m = coin(rng) ? o.spike_m : -o.spike_m;
    s.samples = static_cast<int>(std::min<std::size_t>(length(rng), n - s.first_sample));
  }
  std::sort(drawn.begin(), drawn.end(),
            [](const SynthSpike& a, const SynthSpike& b) { return a.first_sample < b.first_sample; });
  for (const SynthSpike& s : drawn) {
    if (!spikes->empty() && s.first_sample < spikes->back().first_sample + 32) continue;
    std::vector<float>& ch = s.probe == 0 ? record->x_m : record->y_m;
    for (int j = 0; j < s.samples; ++j)
      ch[s.first_sample + j] = static_cast<float>(ch[s.first_sample + j] + s.height_m);
    spikes->push_back(s);
  }
}

void PutMark(const Plan& p, const Phase& phase, SynthTruth* truth) {
  const double t = phase.t;
  truth->mark_s.push_back(t - p.t0);
  truth->mark_rpm.push_back(RadPerSecToRpm(p.profile.Omega(t)));
  truth->mark_state.push_back(phase.s);
}

// Simulates from the record's start to its end chunk by chunk, sampling the record's instants
// and the marks (samples do not change the integration: they interpolate accepted steps).
bool SampleRecord(const SynthOptions& o, const Plan& p, Phase* phase, RawRecord* record,
                  SynthTruth* truth, SimulationStats* stats, std::string* error) {
  Channels channels(o, record, p.first_mark, &p.pulse);
  // The first sample is the start state itself; Advance samples (t, t_end].
  channels.Put(0.0, p.profile.Theta(p.t0), phase->s.x, phase->s.y);
  std::size_t next = 1, mark = 0;
  if (!p.marks.empty() && p.marks[0] <= p.t0) PutMark(p, *phase, truth), mark = 1;
  std::vector<double> times;
  std::vector<std::uint8_t> is_sample, is_mark;
  std::vector<SampleT<double>> samples;
  while (next < p.samples || mark < p.marks.size()) {
    const double t_end = std::min(p.t_end, phase->t + o.chunk_s);
    times.clear(), is_sample.clear(), is_mark.clear();
    for (;;) {
      const double ts = p.SampleTime(next, o.sample_rate_hz);
      const bool s_ok = next < p.samples && ts <= t_end;
      const bool m_ok = mark < p.marks.size() && p.marks[mark] <= t_end;
      if (!s_ok && !m_ok) break;
      const bool take_sample = s_ok && (!m_ok || ts <= p.marks[mark]);
      const bool take_mark = m_ok && (!take_sample || ts == p.marks[mark]);
      times.push_back(take_sample ? ts : p.marks[mark]);
      is_sample.push_back(take_sample);
      is_mark.push_back(take_mark);
      next += take_sample, mark += take_mark;
    }
    samples.clear();
    const SimulationStatus st =
        Advance(o.model, p.profile, o.integrator, phase, t_end, times, &samples, stats);
    if (!st.ok || samples.size() != times.size()) {
      *error = st.ok ? "internal: the integrator returned too few samples" : st.message;
      return false;
    }
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const SampleT<double>& s = samples[i];
      if (is_sample[i]) channels.Put(s.t - p.t0, s.theta, s.x, s.y);
      if (is_mark[i]) PutMark(p, Phase{s.t, State{s.x, s.y, s.vx, s.vy}, Mode(), 0.0}, truth);
    }
    if (t_end >= p.t_end) break;
  }
  return true;
}

}  // namespace

std::string_view SynthKeyphasorName(SynthKeyphasor k) {
  return k == SynthKeyphasor::kTtl ? "ttl" : "notch";
}
bool ParseSynthKeyphasor(std::string_view text, SynthKeyphasor* k) {
  if (text == "notch") return *k = SynthKeyphasor::kNotch, true;
  if (text == "ttl") return *k = SynthKeyphasor::kTtl, true;
  return false;
}
std::string_view SynthStartName(SynthStart s) {
  return s == SynthStart::kRest ? "rest" : s == SynthStart::kRub ? "rub" : "settled";
}
bool ParseSynthStart(std::string_view text, SynthStart* s) {
  if (text == "settled") return *s = SynthStart::kSettled, true;
  if (text == "rest") return *s = SynthStart::kRest, true;
  if (text == "rub") return *s = SynthStart::kRub, true;
  return false;
}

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
  const double swing = keyphasor == SynthKeyphasor::kTtl ? ttl_high_V : pulse_V;
  if (!(keyphasor_noise_V >= 0.0 && keyphasor_noise_V < 0.1 * swing))
    return fail("keyphasor noise must be below a tenth of the pulse height");
  if (!(pulse_V > 0.0)) return fail("notch depth must be > 0 V");
  if (!(edge_width_rev > 0.0 && pulse_width_rev > edge_width_rev && pulse_width_rev < 0.25))
    return fail("notch width must exceed its edge width and stay below a quarter revolution");
  if (!(ttl_high_V > 0.0 && ttl_high_V <= 100.0)) return fail("--ttl-high must be in (0, 100] V");
  if (!(ttl_width_deg > 0.0 && ttl_width_deg <= 90.0)) return fail("--ttl-width must be in (0, 90] deg");
  if (keyphasor == SynthKeyphasor::kTtl && ttl_width_deg / 360.0 * 60.0 / max_rpm * sample_rate_hz < 1.0)
    return fail("--ttl-width " + FormatG(ttl_width_deg) + " deg is shorter than one sample at " +
                FormatG(max_rpm) + " rpm and " + FormatG(sample_rate_hz) +
                " Hz: pulses would be missed (a wider pulse or a higher --sample-rate)");
  const double s = std::sin((probe_angle_y_deg - probe_angle_x_deg) * kPi / 180.0);
  if (std::fabs(s) < 0.1) return fail("probe angles are (nearly) parallel");
  if (settle_revs < 0) return fail("settle revolutions must be >= 0");
  if (!(dwell_s >= 0.0 && dwell_s <= 3600.0)) return fail("--dwell must be in [0, 3600] s");
  const double total = dwell_s + std::fabs(to_rpm - from_rpm) / rate_rpm_per_s;
  if (!(record_start_s >= 0.0 && record_start_s < total))
    return fail("--record-start must be in [0, " + FormatG(total) + ") s (the dwell plus the ramp)");
  if (!(spike_rate_per_s >= 0.0 && spike_rate_per_s <= 0.01 * sample_rate_hz))
    return fail("--spike-rate must be in [0, 1% of the sample rate] per s");
  if (!(spike_m >= 0.0 && spike_m < 1e-2)) return fail("--spike must be in [0, 10 mm)");
  if (spike_rate_per_s > 0.0 && spike_m <= 0.0) return fail("--spike-rate > 0 needs --spike > 0");
  if (!(drop_pulses >= 0.0 && drop_pulses <= 0.3)) return fail("--drop-pulses must be in [0, 0.3]");
  if (!(runout_m >= 0.0 && runout_m < 1e-3)) return fail("--runout must be in [0, 1 mm)");
  if (!(chunk_s > 0.0)) return fail("chunk_s must be > 0");
  return integrator.IsValid(why);
}

bool SynthesizeRecord(const SynthOptions& o, RawRecord* record, SimulationStats* stats,
                      std::string* error, SynthTruth* truth) {
  if (!o.IsValid(error)) return false;
  const Plan plan = MakePlan(o);
  Phase phase;
  if (!StartPhase(o, &phase, stats, error)) return false;
  if (plan.t0 > 0.0) {  // the button is pressed later: run up to it unrecorded
    const std::vector<double> none;
    std::vector<SampleT<double>>* no_samples = nullptr;
    const SimulationStatus st =
        Advance(o.model, plan.profile, o.integrator, &phase, plan.t0, none, no_samples, stats);
    if (!st.ok) return *error = st.message, false;
  }
  *record = RawRecord();
  record->source = "rubid synth";
  record->reference = SpeedReference::kKeyphasor;
  record->time_s.reserve(plan.samples);
  record->x_m.reserve(plan.samples);
  record->y_m.reserve(plan.samples);
  record->keyphasor_V.reserve(plan.samples);
  SynthTruth local;
  SynthTruth* t = truth ? truth : &local;
  *t = SynthTruth();
  if (!SampleRecord(o, plan, &phase, record, t, stats, error)) return false;
  t->pulse = plan.pulse;
  t->record_start_s = plan.t0;
  t->ramp_start_s = o.dwell_s - plan.t0;
  AddSpikes(o, record, &t->spikes);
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
  v.push_back({"from_rpm", FirstRpm(o)});
  v.push_back({"to_rpm", LastRpm(o)});
  v.push_back({"rate_rpm_per_s", o.rate_rpm_per_s});
  const char* start = o.start == SynthStart::kRest ? "rest (x = y = 0, at rest) at the start speed"
                      : o.start == SynthStart::kRub ? "on the stop, whirling forward, then settled"
                                                    : "linear steady state at the start speed, then settled";
  v.push_back({"start", std::string(start)});
  v.push_back({"settle_revs", std::int64_t{o.start == SynthStart::kRest ? 0 : o.settle_revs}});
  v.push_back({"dwell_s", o.dwell_s});
  v.push_back({"record_start_s", o.record_start_s});
  v.push_back({"sample_rate_Hz", o.sample_rate_hz});
  v.push_back({"noise_m", o.noise_m});
  v.push_back({"noise_model", std::string("Gaussian, independent per sample and probe")});
  v.push_back({"keyphasor_noise_V", o.keyphasor_noise_V});
  v.push_back({"keyphasor", std::string(SynthKeyphasorName(o.keyphasor))});
  if (o.keyphasor == SynthKeyphasor::kNotch) {
    v.push_back({"keyphasor_notch_V", o.pulse_V});
    v.push_back({"keyphasor_notch_width_rev", o.pulse_width_rev});
  } else {
    v.push_back({"keyphasor_ttl_high_V", o.ttl_high_V});
    v.push_back({"keyphasor_ttl_width_deg", o.ttl_width_deg});
  }
  v.push_back({"drop_pulses", o.drop_pulses});
  v.push_back({"spike_rate_per_s", o.spike_rate_per_s});
  v.push_back({"spike_m", o.spike_m});
  v.push_back({"runout_pp_m", o.runout_m});
  v.push_back({"runout_model", std::string("fixed on the shaft: 1X, 2X, 3X, 4X at 1, 0.5, 0.2, 0.1, "
                                           "seeded phases, scaled to runout_pp_m pk-pk")});
  v.push_back({"seed", static_cast<std::int64_t>(o.seed)});
  v.push_back({"rng", std::string("std::mt19937_64")});
  v.push_back({"integrator_rtol", o.integrator.rtol});
  return v;
}

bool WriteTruthCsv(const SynthTruth& t, const std::string& path, std::string* error) {
  return WriteFileAtomic(
      path,
      [&](std::ostream& os) {
        os << "mark,time_s,speed_rpm,x_um,y_um,vx_mm_per_s,vy_mm_per_s,pulse\n";
        char line[192];
        for (std::size_t i = 0; i < t.mark_s.size() && os; ++i) {
          const State& s = t.mark_state[i];
          const int n = std::snprintf(line, sizeof line, "%zu,%.12g,%.9g,%.9g,%.9g,%.9g,%.9g,%d\n", i,
                                      t.mark_s[i], t.mark_rpm[i], s.x * 1e6, s.y * 1e6, s.vx * 1e3,
                                      s.vy * 1e3, i < t.pulse.size() ? int{t.pulse[i]} : 1);
          os.write(line, n);
        }
      },
      error);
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
