// The result.json document between the writer and the reader (private to src/fit).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "rubid/fit/result_json.h"

namespace rubid::result_internal {

// ordered_json keeps the writer's key order when a later stage rewrites the file.
using json = nlohmann::ordered_json;

json ResultDocument(const FitRun& run);
bool ReadResultDocument(const json& doc, const std::string& source, FitResult* result,
                        std::string* error);
// Errors name the source: "SOURCE: not valid JSON: ...".
bool ParseDocument(const std::string& json_text, const std::string& source, json* doc,
                   std::string* error);

}  // namespace rubid::result_internal
