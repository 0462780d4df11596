// One speed sweep as the measurement store holds it: what it is (metadata), the reduced table
// (one row per speed bin), and optionally the revolutions and the raw channels it came from.
// A simulated sweep has the same shape without raw channels.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "rubid/measurements/raw_record.h"

namespace rubid {

enum class SweepDirection { kUp, kDown };
std::string_view DirectionName(SweepDirection d);  // "up", "down"
bool ParseDirection(std::string_view text, SweepDirection* d);

// One column of the reduced table. Names carry the unit (pp_x_um); `unit` says it again for
// readers of the file. Integer columns (n_revs, period) are written as integers.
struct ReducedColumn {
  std::string name;
  std::string unit;         // "rpm", "um", "deg", "1" (a count), "rev"
  std::string description;  // one line for h5dump readers
  bool integer = false;
  std::vector<double> values;
};

struct ReducedTable {
  std::vector<ReducedColumn> columns;
  std::size_t rows() const { return columns.empty() ? 0 : columns.front().values.size(); }
  const ReducedColumn* Find(std::string_view name) const;
};

// Adds the columns first_rev and bin_revs: each bin is the revolutions
// [first_rev, first_rev + bin_revs) of the sweep's revolutions/start_s (a reduction from raw).
void AddRevolutionSpans(const std::vector<int>& first_rev, const std::vector<int>& bin_revs,
                        ReducedTable* table);
// The full spectrum of every bin (features/full_spectrum.h), as the store holds it: one line of
// forward/reverse amplitudes per row of the reduced table, in sweep order.
struct FullSpectrumTable {
  std::vector<double> order;     // signed orders, X (reverse < 0 < forward)
  std::vector<double> amp_pp_um; // rows x order.size(), row-major: um pk-pk (NaN: not on the window)
  std::vector<int> n_revs;       // per row: revolutions in the DFT window
  std::string window = "rectangular";  // over whole revolutions (synchronous: no leakage)
  std::size_t rows() const { return order.empty() ? 0 : amp_pp_um.size() / order.size(); }
  double At(std::size_t row, std::size_t k) const { return amp_pp_um[row * order.size() + k]; }
};
// A metadata attribute whose name carries its unit (noise_m, sample_rate_Hz, Kc_N_per_m).
struct NamedValue {
  std::string name;
  std::variant<double, std::int64_t, std::string> value;
};

struct SweepInfo {
  std::string name;                 // group name under /sweeps; no '/', not empty
  bool synthetic = false;           // made by rubid (synth or simulate), not recorded on a rig
  double clearance_m = 0.0;         // set clearance to the protrusion, m
  SweepDirection direction = SweepDirection::kUp;
  double probe_angle_x_deg = 0.0;   // probe axes from horizontal toward +y (the protrusion), deg
  double probe_angle_y_deg = 90.0;
  std::string source;               // CSV it was imported from, or what produced it
  double rig_m_kg = 1.25;           // rig parameters (defaults: Table 1 of the paper)
  double rig_c_kg_per_s = 8.5;
  double rig_k_N_per_m = 35000.0;
  // Reduction settings (0 / "" when the sweep was not reduced from raw data).
  double bin_rpm = 0.0;
  int samples_per_rev = 0;
  std::string slow_roll = "off";    // "off", "vector", "waveform"
  double noise_estimate_m = 0.0;    // probe noise estimated from the record, m rms (0: none)
  // A stepped sweep of holds (a System 1 import): revolutions/start_s is a constructed timeline,
  // each hold this many unmeasured revolutions (revolution_used 0) at its speed, then its
  // record's revolutions. 0: the revolutions are a record's own.
  int hold_settle_revs = 0;
  std::vector<std::string> findings;  // keyphasor and reduction findings, for the user
  // Synthesised sweeps: the generating parameters, the noise, the seed (group `synthesis`).
  std::vector<NamedValue> synthesis;
};

struct Sweep {
  SweepInfo info;
  ReducedTable reduced;
  // Per row of reduced: the full spectrum (imported and simulated sweeps; absent in stores
  // written before it).
  std::optional<FullSpectrumTable> full_spectrum;
  std::vector<double> revolution_start_s;   // keyphasor events, s (empty when not from raw)
  std::vector<std::uint8_t> revolution_used;
  // The marks estimated from all detected ones at once (shaft_angle.h), one per start_s; the
  // reduction resampled with these. Empty in stores written before them (the fit then estimates
  // them at load).
  std::vector<double> angle_start_s;
  std::vector<double> angle_breaks_rev;     // breaks of the speed profile found, revolution number
  double angle_sample_interval_s = 0.0;     // raw sample interval the estimate assumed, s (0: unknown)
  std::optional<RawRecord> raw;             // absent for simulated sweeps (and when not loaded)
  std::size_t raw_samples = 0;              // reading: samples in the file's raw channels (0: none)
};

}  // namespace rubid
