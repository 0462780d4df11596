// libFuzzer target: the TOML fit configuration (the text of a fits/*.toml), as `rubid fit`
// reads it: ParseFitConfig, then IsValid (every contradiction refused with its own message),
// then the command-line overrides. A failure must name the file; a config that parses and is
// valid must stay valid when written back through the same overrides with nothing to override.
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "rubid/fit/config.h"

namespace rubid::fuzz {

int FuzzFitConfig(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string name = "fuzz.toml";
  FitConfig config;
  std::string error;
  if (!ParseFitConfig(text, name, &config, &error)) {
    Require(error.find(name) != std::string::npos, "a config error names the file");
    return 0;
  }
  std::string why;
  const bool valid = config.IsValid(&why);
  Require(valid || why.rfind(name + ": ", 0) == 0, "a contradiction names the file first");
  if (!valid) return 0;
  FitConfig same = config;
  Require(ApplyOverrides(FitOverrides{}, &same, &error), "no overrides cannot fail");
  Require(same.IsValid(&why), "no overrides keep a valid config valid");
  // A command-line override of every free parameter's start to its lower bound stays checkable.
  FitOverrides o;
  for (const std::string& p : config.free) {
    const auto it = config.parameters.find(p);
    if (it != config.parameters.end()) o.sets.push_back(p + "=" + std::to_string(it->second.lower));
  }
  FitConfig moved = config;
  if (ApplyOverrides(o, &moved, &error)) {
    moved.IsValid(&why);  // may be refused (rounding at a bound), must not crash
  } else {
    Require(!error.empty(), "a refused override says why");
  }
  return 0;
}

}  // namespace rubid::fuzz

#ifndef RUBID_FUZZ_NO_ENTRY
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return rubid::fuzz::FuzzFitConfig(data, size);
}
#endif
