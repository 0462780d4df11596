// The misfit analysis inside result.json (private to src/rank): its inputs read from the fit's
// sweeps, curves and residuals, and the analysis written back (docs/result-schema.md).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rubid/rank/misfit.h"

namespace rubid::rank_internal {

using json = nlohmann::ordered_json;

// One input per law that has a fit and residuals (or curves and numeric sigmas), in file order.
// Errors name the source and the field.
bool ReadMisfitInputs(const json& doc, const std::string& source, std::vector<MisfitInput>* inputs,
                      std::string* error);

json MisfitJson(const MisfitAnalysis& a);

}  // namespace rubid::rank_internal
