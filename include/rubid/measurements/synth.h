// Synthetic raw records: a simulated continuous run-up (or run-down) sampled like an acquisition
// system would, with Gaussian probe noise and a keyphasor notch. Such records are for testing
// and demonstration; the store marks everything made from them synthetic.
#pragma once

#include <cstdint>
#include <string>

#include "rubid/measurements/raw_record.h"
#include "rubid/measurements/sweep.h"
#include "rubid/model/model.h"
#include "rubid/simulate/simulate.h"

namespace rubid {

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
  int settle_revs = 200;           // from the linear steady state at the start speed
  std::uint64_t seed = 1;          // std::mt19937_64 seed for both noises
  double chunk_s = 1.0;            // simulate this long at a time (bounds the sample buffer)
  IntegratorOptions integrator;
  bool IsValid(std::string* why) const;
};

// Simulates the record. Its keyphasor marks (theta = 2 pi n) are the half-depth points of the
// notch's leading edge.
bool SynthesizeRecord(const SynthOptions& options, RawRecord* record, SimulationStats* stats,
                      std::string* error);

// The generating parameters as store attributes (names carry units: Kc_N_per_m, noise_m, ...).
std::vector<NamedValue> SynthesisAttributes(const SynthOptions& options);

// Writes a record as CSV (time_s, x_um, y_um, keyphasor_V or speed_rpm), through a temporary
// file renamed on success.
bool WriteRawCsv(const RawRecord& record, const std::string& path, std::string* error);

}  // namespace rubid
