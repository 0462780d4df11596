// Whole-file writes that never leave partial output: a temporary file in the same folder,
// renamed over the target on success.
#pragma once

#include <string>
#include <string_view>

namespace rubid {

// Writes content to path atomically. On failure the target is untouched, the temporary removed,
// and error names the path and the reason.
bool WriteFileAtomic(const std::string& path, std::string_view content, std::string* error);

// Reads a whole file; error names the path when it cannot be opened or read.
bool ReadWholeFile(const std::string& path, std::string* content, std::string* error);

}  // namespace rubid
