// Text helpers shared by the CSV readers (rubid's own records and System 1 exports).
#pragma once

#include <string>
#include <string_view>

namespace rubid {

// A CSV field without the blanks (space, tab) around it and one pair of enclosing double quotes.
std::string_view TrimField(std::string_view s);
// ASCII lower case (units and keys are matched case-blind).
std::string Lower(std::string_view s);

}  // namespace rubid
