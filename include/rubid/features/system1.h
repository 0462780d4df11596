// Waveforms exported from Bently Nevada System 1 (or ADRE) as CSV: one file per probe, each a
// sequence of records. A record is `key,value` header lines (Machine Name first, then Point
// Name, Sample Speed, Variable "Disp Wf(128X/16revs)...", X-Axis Unit, Y-Axis Unit, Timestamp,
// ...) followed by an `X-Axis Value,Y-Axis Value` row and the samples. The waveforms are
// keyphasor-synchronous: sample j of a record sits at shaft angle 2 pi j / S from the mark, so
// no keyphasor channel is needed and no resampling is done. Layout: docs/measurement-format.md.
//
// The records of the x probe and of the y probe (paired in file order) make a stepped sweep:
// one hold per record, one speed bin per hold.
#pragma once

#include <string>
#include <vector>

#include "rubid/features/import.h"
#include "rubid/measurements/sweep.h"

namespace rubid {

// One waveform record of a System 1 export, in SI.
struct System1Record {
  std::string file;             // file name as given
  long first_line = 0;          // line of its Machine Name (1-based)
  long data_line = 0;           // line of its first sample
  std::string machine, point, variable, timestamp;  // as written ("" when absent)
  double sample_speed_rpm = 0;  // the Sample Speed line, rpm (0: absent)
  int samples_per_rev = 0;      // S of "(SX/Nrevs)" in Variable
  int revs = 0;                 // N of "(SX/Nrevs)"
  double rpm = 0;               // speed from the X axis: 60 / (S x mean sample interval)
  std::vector<double> time_s;   // X axis, s from the record's mark
  std::vector<double> value_m;  // Y axis, m along the probe's axis
};

// Whether the file looks like a System 1 / ADRE export (its first non-blank line, past a BOM,
// is a `Machine Name,...` line). *why says what the first line is when it is not.
bool IsSystem1Csv(const std::string& path, std::string* why);

// Reads every record of a System 1 export. Fails naming the file, the line and the problem: a
// first line that is not `Machine Name`, a missing or unparsable Variable "(SX/Nrevs)", an
// X-Axis Unit other than ms or s, a Y-Axis Unit other than um (µm as UTF-8 or Latin-1), mil, mm
// or m, a sample count other than S x N, a non-numeric cell, a time that does not increase or is
// not evenly spaced, a Sample Speed more than 2 % from the X axis's speed.
bool ReadSystem1Csv(const std::string& path, std::vector<System1Record>* records,
                    std::string* error);

// Imports a stepped sweep from the x-probe file and the y-probe file: records paired in file
// order (equal counts, S, N, and speeds within 0.5 %), speeds stepping in options.direction.
// Each hold becomes options.hold_settle_revs unmeasured revolutions then the record's own
// revolutions, on a constructed timeline (revolutions/start_s; docs/measurement-format.md):
// the fit replays it as holds at constant speed, each settling from the previous one. The
// reduction (probe angles, slow roll, features, full spectrum, noise) is the import's; no raw
// channels are stored (the records have no common time axis).
bool ImportSystem1(const std::string& x_path, const std::string& y_path,
                   const ImportOptions& options, Sweep* sweep, std::string* error);

}  // namespace rubid
