// Pieces every subcommand shares: building a model from --law/--set, and atomic output.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "rubid/model/model.h"

namespace rubid::cli {

// Model with the named law and NAME=VALUE settings (units allowed); throws std::invalid_argument
// naming the setting on an unknown name, a bad value or an invalid model.
// The same --set given twice, or a parameter the law does not have, is refused.
Model ModelFromArgs(const std::string& law, const std::vector<std::string>& sets);

// Applies one NAME=VALUE setting to a model (ParseParameterAssignment, rubid/fit/config.h; option
// names the flag in messages); throws as above.
void ApplySetting(const std::string& setting, Model* model, const std::string& option = "--set");

// Checks an output path before any work starts (PrepareOutputPath, rubid/util/output_path.h);
// throws std::invalid_argument naming the option and the path.
void PrepareOutput(const std::string& path, const std::string& option = "-o");

// Writes a file through a temporary in the same folder (".~NAME.PID"), flushed to disk and
// renamed on success, so that a failure or a kill half-way leaves any previous file intact.
// A killed process cannot remove its temporary: at most one ".~NAME.PID" per killed run remains.
void AtomicWrite(const std::string& path, const std::function<void(std::ostream&)>& write);

// "-", /dev/stdout: the output goes to standard output, so the command's messages go to stderr.
bool IsStdout(const std::string& path);
// A fit's folder stands for its result.json (`rubid report out/` as `rubid report out/result.json`).
std::string ResultJsonPath(const std::string& path);

// A number as the user would write it back in a message ("1e-09", "1600", "nan").
std::string Num(double v);

}  // namespace rubid::cli
