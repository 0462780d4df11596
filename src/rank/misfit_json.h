// The misfit analysis inside result.json (private to src/rank): its inputs taken from the fit's
// sweeps, curves and residuals as the result reader gives them, and the analysis written back
// (docs/result-schema.md).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rubid/fit/result_json.h"
#include "rubid/rank/misfit.h"

namespace rubid::rank_internal {

using json = nlohmann::ordered_json;

// One input per law that is not excluded (LawSummary::Exclusion) and has residuals (or curves
// and numeric sigmas), in file order.
std::vector<MisfitInput> MisfitInputs(const FitResult& result);

json MisfitJson(const MisfitAnalysis& a);

}  // namespace rubid::rank_internal
