#include "cli_common.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <unistd.h>

#include "rubid/util/units.h"

namespace rubid::cli {

void ApplySetting(const std::string& setting, Model* model) {
  const auto eq = setting.find('=');
  if (eq == std::string::npos) {
    throw std::invalid_argument("--set '" + setting + "': expected NAME=VALUE");
  }
  const std::string name = setting.substr(0, eq), text = setting.substr(eq + 1);
  if (name == "rebound_friction") {
    if (text != "0" && text != "1" && text != "true" && text != "false") {
      throw std::invalid_argument("--set '" + setting + "': rebound_friction takes 0/1");
    }
    model->rebound_friction = text == "1" || text == "true";
    return;
  }
  double* slot = FindParameter(*model, name);
  if (!slot) {
    throw std::invalid_argument("--set '" + setting + "': unknown parameter '" + name +
                                "' (names: m c k e beta db d Rs Kc mu nu Kh hc_alpha)");
  }
  std::string why;
  double v;
  if (!ParseParameterValue(name, text, model->k, &v, &why)) {
    throw std::invalid_argument("--set '" + setting + "': " + why);
  }
  *slot = v;
}

Model ModelFromArgs(const std::string& law, const std::vector<std::string>& sets) {
  Model model;
  if (!ParseLaw(law, &model.law)) {
    throw std::invalid_argument("--law '" + law + "': unknown (piecewise, rebound, hunt-crossley)");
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

void AtomicWrite(const std::string& path, const std::function<void(std::ostream&)>& write) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path tmp = target.parent_path() /
                       (".~" + target.filename().string() + "." + std::to_string(getpid()));
  {
    std::ofstream os(tmp);
    if (!os) throw std::runtime_error("cannot write " + tmp.string());
    try {
      write(os);
    } catch (...) {
      os.close();
      fs::remove(tmp);
      throw;
    }
    os.flush();
    if (!os) {
      os.close();
      fs::remove(tmp);
      throw std::runtime_error("write to " + path + " failed");
    }
  }
  fs::rename(tmp, target);
}

}  // namespace rubid::cli
