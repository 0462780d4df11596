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
Model ModelFromArgs(const std::string& law, const std::vector<std::string>& sets);

// Applies one NAME=VALUE setting to a model; throws as above.
void ApplySetting(const std::string& setting, Model* model);

// Writes a file through a temporary in the same folder, renamed on success, so that a failure
// or a kill half-way leaves any previous file intact and no partial output behind.
void AtomicWrite(const std::string& path, const std::function<void(std::ostream&)>& write);

}  // namespace rubid::cli
