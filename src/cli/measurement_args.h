// Command-line values shared by import, synth and info: clearance, probe angles, rig parameters.
#pragma once

#include <string>
#include <vector>

#include "rubid/features/import.h"
#include "rubid/measurements/sweep.h"

namespace rubid::cli {

// "0.1mm", "100um", "4mil": a clearance in (0, 10 mm]; a bare number is metres, so "0.1" is
// refused as implausible (with a hint).
bool ParseClearance(const std::string& text, double* metres, std::string* why);
// "X_DEG,Y_DEG", e.g. "0,90" or "-45,45" (degrees; "45deg" is accepted too).
bool ParseProbeAngles(const std::string& text, double* x_deg, double* y_deg, std::string* why);
// NAME=VALUE for the rig parameters m, c, k (e.g. k=35N/mm).
bool ApplyRigSettings(const std::vector<std::string>& sets, ImportOptions* options,
                      std::string* why);
// Before any work: the output's folder can be written (made when missing), the output is not the
// input record, and with --append an existing output is a store without a sweep of this name.
bool CheckStoreOutput(const std::string& out, bool append, const std::string& sweep_name,
                      const std::string& input, std::string* why);
// A one-paragraph summary of a sweep for the terminal (used by import, synth and info).
std::string DescribeSweep(const Sweep& sweep, bool verbose);
std::string Fixed(double v, int decimals);
// " (1.23 MB)" for a regular file; "" for standard output, a device or a FIFO.
std::string SizeNote(const std::string& path);

}  // namespace rubid::cli
