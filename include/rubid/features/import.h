// CSV record -> reduced sweep: the one code path of `rubid import` and `rubid synth`.
#pragma once

#include <string>
#include <vector>

#include "rubid/measurements/csv_reader.h"
#include "rubid/measurements/despike.h"
#include "rubid/measurements/keyphasor.h"
#include "rubid/features/reduce.h"
#include "rubid/measurements/shaft_angle.h"
#include "rubid/measurements/sweep.h"

namespace rubid {

struct ImportOptions {
  std::string name;            // sweep name; empty: the CSV file name without extension
  double clearance_m = 0.0;    // set clearance to the protrusion, m (required, > 0)
  SweepDirection direction = SweepDirection::kUp;
  double rig_m_kg = 1.25;      // rig parameters stored with the sweep (Table 1 of the paper)
  double rig_c_kg_per_s = 8.5;
  double rig_k_N_per_m = 35000.0;
  bool keep_raw = true;        // store the raw channels with the sweep
  CsvReadOptions csv;
  DespikeOptions despike;      // probe spikes removed before the reduction (raw/ keeps them)
  KeyphasorOptions keyphasor;
  ReduceOptions reduce;        // also holds the probe angles
  // The marks the order tracking resamples with: estimated from all detected ones at once
  // (sample_interval_s 0: the record's mean sample interval; speed-channel records: unknown).
  ShaftAngleOptions shaft_angle;
  // Stepped imports (System 1 records, system1.h): unmeasured revolutions at each hold's speed
  // before its record, so that the fit's replay settles from the previous hold (as `rubid
  // sweep` holds settle: 100 by default).
  int hold_settle_revs = 100;
  bool IsValid(std::string* why) const;
};

// Reads, order-tracks and reduces a CSV record into a sweep (not yet written anywhere).
// Notes for the user (ignored columns, findings) go to sweep->info.findings as well.
// Errors name the CSV file and, where the problem is in a cell, the line and column.
bool ImportCsv(const std::string& csv_path, const ImportOptions& options, Sweep* sweep,
               std::string* error);

}  // namespace rubid
