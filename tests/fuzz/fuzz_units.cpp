// libFuzzer target: unit-carrying values, as `--set NAME=VALUE` and config files give them.
// The input is NAME=TEXT (or only TEXT). It goes to ParseParameterValue (when NAME is given),
// to ParseQuantity in every dimension, and to the CLI's --set path (ModelFromArgs). A success
// must be finite; a failure must say why.
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "../../src/cli/cli_common.h"
#include "fuzz_support.h"
#include "rubid/util/units.h"

namespace rubid::fuzz {

int FuzzUnits(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const auto eq = input.find('=');
  const std::string name = eq == std::string::npos ? "" : input.substr(0, eq);
  const std::string text = eq == std::string::npos ? input : input.substr(eq + 1);

  double value = 0.0;
  std::string why;
  if (!name.empty()) {
    for (double k : {35000.0, 1e-300, 1e300}) {
      why.clear();
      if (rubid::ParseParameterValue(name, text, k, &value, &why)) {
        Require(std::isfinite(value), "a parsed parameter is finite");
      } else {
        Require(!why.empty(), "a refused parameter says why");
      }
    }
  }
  for (const char* dim : {"length", "angle", "speed", "time", "none", "stiffness", "mass",
                          "damping", "hertzian stiffness", "inverse velocity", "bogus"}) {
    why.clear();
    if (rubid::ParseQuantity(text, dim, &value, &why)) {
      Require(std::isfinite(value), "a parsed quantity is finite");
    } else {
      Require(!why.empty(), "a refused quantity says why");
    }
  }
  // The CLI's path: a model from --set, validated; bad input is an invalid_argument.
  try {
    const rubid::Model m = rubid::cli::ModelFromArgs("piecewise", {input});
    std::string valid;
    Require(m.IsValid(&valid), "ModelFromArgs returns a valid model");
  } catch (const std::invalid_argument& e) {
    Require(e.what()[0] != '\0', "a refused --set says why");
  }
  return 0;
}

}  // namespace rubid::fuzz

#ifndef RUBID_FUZZ_NO_ENTRY
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return rubid::fuzz::FuzzUnits(data, size);
}
#endif
