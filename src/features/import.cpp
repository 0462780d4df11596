#include "rubid/features/import.h"

#include <cmath>
#include <filesystem>

#include "rubid/measurements/store.h"
#include "rubid/features/feature_table.h"

namespace rubid {

bool ImportOptions::IsValid(std::string* why) const {
  if (!(clearance_m > 0.0 && clearance_m < 0.1)) {
    *why = "clearance must be in (0, 100) mm";
    return false;
  }
  if (!(rig_m_kg > 0.0 && rig_c_kg_per_s >= 0.0 && rig_k_N_per_m > 0.0)) {
    *why = "rig parameters must be m > 0, c >= 0, k > 0";
    return false;
  }
  if (hold_settle_revs < 0 || hold_settle_revs > 100000) {
    *why = "hold settle revolutions must be in [0, 100000]";
    return false;
  }
  if (!name.empty() && !IsValidSweepName(name, why)) return false;
  return csv.IsValid(why) && despike.IsValid(why) && keyphasor.IsValid(why) &&
         reduce.IsValid(why) && shaft_angle.IsValid(why);
}

bool ImportCsv(const std::string& csv_path, const ImportOptions& options, Sweep* sweep,
               std::string* error) {
  std::string why;
  if (!options.IsValid(&why)) {
    *error = csv_path + ": " + why;
    return false;
  }
  RawRecord raw;
  std::vector<std::string> notes;
  if (!ReadRawCsv(csv_path, options.csv, &raw, &notes, error)) return false;
  // Spikes out before anything reads the probes; put back afterwards, so raw/ is as read.
  DespikeResult spikes_x, spikes_y;
  if (options.despike.enabled) {
    DespikeChannel(options.despike, &raw.x_m, &spikes_x);
    DespikeChannel(options.despike, &raw.y_m, &spikes_y);
    for (const auto& [name, r] : {std::pair{"x", &spikes_x}, std::pair{"y", &spikes_y}}) {
      std::string note = DespikeFinding(name, options.despike, *r, raw.time_s);
      if (!note.empty()) notes.push_back(std::move(note));
    }
  }

  const bool kp = raw.reference == SpeedReference::kKeyphasor;
  Revolutions revs;
  const bool ok = kp ? RevolutionsFromKeyphasor(raw.time_s, raw.keyphasor_V, options.keyphasor,
                                                &revs, &why)
                     : RevolutionsFromSpeed(raw.time_s, raw.speed_rpm, options.keyphasor, &revs,
                                            &why);
  if (!ok) {
    *error = csv_path + ": " + (kp ? "keyphasor_V" : "speed_rpm") + ": " + why;
    return false;
  }
  for (const KeyphasorFinding& f : revs.findings) notes.push_back(f.message);

  // The shaft angle from all marks at once: the resampling follows the shaft, not the jitter of
  // each detected mark. Where it cannot be estimated, the detected marks are used (and said so).
  ShaftAngleOptions ao = options.shaft_angle;
  if (ao.sample_interval_s == 0.0 && kp)
    ao.sample_interval_s = (raw.time_s.back() - raw.time_s.front()) / (raw.time_s.size() - 1.0);
  ShaftAngle angle;
  Revolutions resampled = revs;
  if (EstimateShaftAngle(revs.start_s, DetectedMarks(revs.start_s, revs.used), ao, &angle, &why))
    resampled.start_s = angle.start_s;
  else
    notes.push_back(why + "; the order tracking uses the detected marks");

  TrackedRecord tracked;
  ReducedSweep reduced;
  if (!OrderTrack(raw, resampled, options.reduce, &tracked, &notes, &why) ||
      !ReduceTracked(tracked, options.direction, options.reduce, &reduced, &why)) {
    *error = csv_path + ": " + why;
    return false;
  }
  notes.insert(notes.end(), reduced.notes.begin(), reduced.notes.end());
  // Revolutions the order tracking dropped (data gaps) count as unused in the store too.
  std::vector<std::uint8_t> used(revs.used.size(), 0);
  for (int r : tracked.rev_index) used[r] = 1;

  *sweep = Sweep();
  SweepInfo& in = sweep->info;
  in.name = options.name.empty() ? std::filesystem::path(csv_path).stem().string() : options.name;
  if (!IsValidSweepName(in.name, &why)) {
    *error = csv_path + ": " + why + "; give one with --name";
    return false;
  }
  in.synthetic = false;
  in.clearance_m = options.clearance_m;
  in.direction = options.direction;
  in.probe_angle_x_deg = options.reduce.probe_angle_x_deg;
  in.probe_angle_y_deg = options.reduce.probe_angle_y_deg;
  in.source = std::filesystem::path(csv_path).filename().string();
  in.rig_m_kg = options.rig_m_kg;
  in.rig_c_kg_per_s = options.rig_c_kg_per_s;
  in.rig_k_N_per_m = options.rig_k_N_per_m;
  in.bin_rpm = options.reduce.bin_rpm;
  in.samples_per_rev = options.reduce.samples_per_rev;
  in.slow_roll = std::string(SlowRollName(options.reduce.slow_roll));
  in.noise_estimate_m = reduced.noise_estimate_m;
  in.findings = std::move(notes);
  sweep->reduced = MakeReducedTable(reduced.bins);
  AddRevolutionSpans(reduced.first_rev, reduced.rev_count, &sweep->reduced);
  sweep->full_spectrum = MakeFullSpectrumTable(reduced.spectra);
  sweep->revolution_start_s = revs.start_s;
  sweep->revolution_used = std::move(used);
  if (!angle.start_s.empty()) {
    sweep->angle_start_s = angle.start_s;
    sweep->angle_breaks_rev = angle.breaks_rev;
    sweep->angle_sample_interval_s = ao.sample_interval_s;
  }
  if (options.keep_raw) {
    RestoreChannel(spikes_x, &raw.x_m);
    RestoreChannel(spikes_y, &raw.y_m);
    sweep->raw = std::move(raw);
  }
  return true;
}

}  // namespace rubid
