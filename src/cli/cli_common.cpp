#include "cli_common.h"

#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

#include "rubid/fit/config.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/output_path.h"

namespace rubid::cli {

void ApplySetting(const std::string& setting, Model* model, const std::string& option) {
  AssignmentRules rules;
  rules.law = model->law;
  rules.k = model->k;
  ParameterAssignment a;
  std::string why;
  if (!ParseParameterAssignment(setting, rules, &a, &why)) {
    throw std::invalid_argument(option + " '" + setting + "': " + why);
  }
  if (a.name == "rebound_friction") model->rebound_friction = a.value != 0.0;
  else *FindParameter(*model, a.name) = a.value;
}

Model ModelFromArgs(const std::string& law, const std::vector<std::string>& sets) {
  Model model;
  if (!ParseLaw(law, &model.law)) {
    throw std::invalid_argument("--law '" + law + "': unknown (piecewise, rebound, hunt-crossley, kelvin-voigt)");
  }
  std::map<std::string, std::string> seen;  // name -> the setting that gave it
  for (const auto& s : sets) {
    const std::string name = s.substr(0, s.find('='));
    const auto [it, fresh] = seen.emplace(name, s);
    if (!fresh) {
      throw std::invalid_argument("--set '" + s + "': " + name + " is already set by '" +
                                  it->second + "' (give each parameter once)");
    }
  }
  // k first, so that "Kc=2000k" means a multiple of the k given on the same line.
  for (const auto& s : sets) {
    if (s.rfind("k=", 0) == 0) ApplySetting(s, &model);
  }
  for (const auto& s : sets) {
    if (s.rfind("k=", 0) != 0) ApplySetting(s, &model);
  }
  std::string why;
  if (!model.IsValid(&why)) throw std::invalid_argument(why);
  return model;
}

void PrepareOutput(const std::string& path, const std::string& option) {
  std::string why;
  if (!PrepareOutputPath(path, &why)) throw std::invalid_argument(option + " " + why);
}

void AtomicWrite(const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::string error;
  if (!WriteFileAtomic(path, write, &error)) throw std::runtime_error(error);
}

bool IsStdout(const std::string& path) {
  OutputTarget t;
  return ResolveOutput(path, &t, nullptr) && t.kind == OutputKind::kDescriptor && t.fd == 1;
}

std::string ResultJsonPath(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec) ? (std::filesystem::path(path) / "result.json").string()
                                                 : path;
}

std::string Num(double v) {
  std::ostringstream s;
  s.precision(8);
  s << v;
  return s.str();
}

}  // namespace rubid::cli
