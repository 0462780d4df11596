// Synthetic raw records: a simulated continuous run-up (or run-down) sampled like an acquisition
// system would, with Gaussian probe noise and a keyphasor notch. Such records are for testing
// and demonstration; the store marks everything made from them synthetic.
//
// By default the record is clean (settled start, t = 0 at a mark, a notch with ramp edges). The
// options below make it look like a DAQ's: a TTL keyphasor sampled with the probes, a start from
// rest with a dwell, recording started at an arbitrary time, probe spikes, dropped keyphasor
// pulses, shaft runout. SynthTruth gives back what a test needs to check an identification.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "rubid/measurements/raw_record.h"
#include "rubid/measurements/sweep.h"
#include "rubid/model/model.h"
#include "rubid/simulate/simulate.h"

namespace rubid {

enum class SynthKeyphasor {
  kNotch,  // 0 V baseline, a notch with linear-ramp edges, the mark at the leading edge's half depth
  kTtl,    // ttl_high_V while the shaft angle is in [0, ttl_width_deg) of a revolution, else 0 V,
           // evaluated at each sample (edges on the sample grid); the mark is the rising edge
};
enum class SynthStart {
  kSettled,  // the Jeffcott steady state at the first speed, settled settle_revs there
  kRest,     // x = y = 0, zero velocity, at the first speed at t = 0 (the start-up transient)
  kRub,      // on the stop (y = d) with the linear orbit's speed, settled settle_revs: the rubbing
             // branch where one exists at the first speed
};
std::string_view SynthKeyphasorName(SynthKeyphasor k);  // "notch", "ttl"
bool ParseSynthKeyphasor(std::string_view text, SynthKeyphasor* k);
std::string_view SynthStartName(SynthStart s);  // "settled", "rest", "rub"
bool ParseSynthStart(std::string_view text, SynthStart* s);

struct SynthOptions {
  Model model;                     // law and parameters; model.d is the clearance
  double from_rpm = 1200.0;        // speed range, rpm (either order)
  double to_rpm = 2100.0;
  double rate_rpm_per_s = 20.0;    // ramp rate magnitude, rpm/s
  SweepDirection direction = SweepDirection::kUp;  // up: from the lower speed; down: the upper
  double sample_rate_hz = 2560.0;  // acquisition rate, Hz
  double noise_m = 1e-6;           // probe noise, m rms (Gaussian, independent per sample)
  double keyphasor_noise_V = 0.05; // keyphasor noise, V rms
  double pulse_V = 10.0;           // notch depth: 0 V baseline, -pulse_V at the notch
  double pulse_width_rev = 0.03;   // notch width at half depth, fraction of a revolution
  double edge_width_rev = 0.02;    // each edge a linear ramp this wide, fraction of a revolution
  double probe_angle_x_deg = 0.0;  // probe axes the record is seen along (contact frame: 0, 90)
  double probe_angle_y_deg = 90.0;
  int settle_revs = 200;           // settled and rub starts: revolutions at the first speed first
  std::uint64_t seed = 1;          // std::mt19937_64 seed for both noises (and, in their own
                                   // streams, spikes, dropped pulses and the runout's phases)
  SynthKeyphasor keyphasor = SynthKeyphasor::kNotch;
  double ttl_high_V = 5.0;         // TTL: level during the pulse, V
  double ttl_width_deg = 5.0;      // TTL: pulse width, shaft degrees (at least one sample wide)
  SynthStart start = SynthStart::kSettled;
  double dwell_s = 0.0;            // hold at the first speed this long before the ramp, s
  double record_start_s = 0.0;     // samples are written from this time after the simulation's
                                   // start (t = 0 of the record's time axis), s
  double spike_rate_per_s = 0.0;   // probe spikes per second of record (Poisson), on one probe each
  double spike_m = 0.0;            // spike height, m (random sign, 1-3 samples long)
  double drop_pulses = 0.0;        // fraction of the record's revolutions without a keyphasor pulse
                                   // (never two in a row, never the first or last), in [0, 0.3]
  double runout_m = 0.0;           // runout, m pk-pk: a pattern fixed on the shaft (1X, 2X, a
                                   // little 3X and 4X, seeded phases) each probe reads at its angle
  double chunk_s = 1.0;            // simulate this long at a time (bounds the sample buffer)
  IntegratorOptions integrator;
  bool IsValid(std::string* why) const;
};

// A probe spike added to the record.
struct SynthSpike {
  std::size_t first_sample;  // index into the record
  int samples;               // 1-3
  int probe;                 // 0: x, 1: y
  double height_m;           // signed
};

// What a synthetic record was made of, on the record's time axis.
struct SynthTruth {
  // Every mark theta = 2 pi n inside the record, dropped pulses included.
  std::vector<double> mark_s;        // s
  std::vector<double> mark_rpm;      // speed at the mark, rpm
  std::vector<State> mark_state;     // exact state at the mark (contact frame, no noise/runout)
  std::vector<std::uint8_t> pulse;   // 1: the keyphasor shows this mark's pulse; 0: dropped
  std::vector<SynthSpike> spikes;    // in time order
  double record_start_s = 0.0;       // simulation time of the record's first sample, s
  double ramp_start_s = 0.0;         // record time the ramp starts (= dwell - record start), s
};

// Simulates the record. Its keyphasor marks (theta = 2 pi n) are the half-depth points of the
// notch's leading edge (TTL: the rising edge, on the sample grid). truth may be null.
bool SynthesizeRecord(const SynthOptions& options, RawRecord* record, SimulationStats* stats,
                      std::string* error, SynthTruth* truth = nullptr);

// The truth as CSV: one row per mark (mark, time_s, speed_rpm, x_um, y_um, vx_mm_per_s,
// vy_mm_per_s, pulse), through a temporary file renamed on success.
bool WriteTruthCsv(const SynthTruth& truth, const std::string& path, std::string* error);

// The generating parameters as store attributes (names carry units: Kc_N_per_m, noise_m, ...).
std::vector<NamedValue> SynthesisAttributes(const SynthOptions& options);

// Writes a record as CSV (time_s, x_um, y_um, keyphasor_V or speed_rpm), through a temporary
// file renamed on success.
bool WriteRawCsv(const RawRecord& record, const std::string& path, std::string* error);

}  // namespace rubid
