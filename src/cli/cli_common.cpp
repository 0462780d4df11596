#include "cli_common.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

#include "rubid/util/atomic_write.h"
#include "rubid/util/output_path.h"
#include "rubid/util/units.h"

namespace rubid::cli {
namespace fs = std::filesystem;

namespace {

// "Kc, mu" for the piecewise law: the contact parameters a --set may name besides the rig's.
std::string LawOwnParameters(ContactLaw law) {
  std::string list;
  for (const char* name : {"Kc", "Cc", "mu", "nu", "Kh", "hc_alpha"}) {
    if (LawHasParameter(law, name)) list += (list.empty() ? "" : ", ") + std::string(name);
  }
  return list;
}

}  // namespace

void ApplySetting(const std::string& setting, Model* model, const std::string& option) {
  const auto eq = setting.find('=');
  if (eq == std::string::npos) {
    throw std::invalid_argument(option + " '" + setting + "': expected NAME=VALUE");
  }
  const std::string name = setting.substr(0, eq), text = setting.substr(eq + 1);
  if (name == "rebound_friction") {
    if (model->law != ContactLaw::kRebound) {
      throw std::invalid_argument(option + " '" + setting + "': rebound_friction belongs to the "
                                  "rebound law, not to " + std::string(LawName(model->law)));
    }
    if (text != "0" && text != "1" && text != "true" && text != "false") {
      throw std::invalid_argument(option + " '" + setting + "': rebound_friction takes 0/1");
    }
    model->rebound_friction = text == "1" || text == "true";
    return;
  }
  double* slot = FindParameter(*model, name);
  if (!slot) {
    throw std::invalid_argument(option + " '" + setting + "': unknown parameter '" + name +
                                "' (names: m c k e beta db d Rs Kc mu nu Kh hc_alpha Cc W W_angle)");
  }
  if (!LawHasParameter(model->law, name)) {
    throw std::invalid_argument(option + " '" + setting + "': the " +
                                std::string(LawName(model->law)) + " law has no parameter " +
                                name + " (its contact parameters: " + LawOwnParameters(model->law) +
                                "; choose the law with --law)");
  }
  std::string why;
  double v;
  if (!ParseParameterValue(name, text, model->k, &v, &why)) {
    throw std::invalid_argument(option + " '" + setting + "': " + why);
  }
  *slot = v;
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
  OutputTarget out;
  std::string why;
  if (!ResolveOutput(path, &out, &why)) throw std::invalid_argument(option + " " + why);
  if (out.kind == OutputKind::kDescriptor) return;
  if (out.kind == OutputKind::kStream) {
    if (::access(out.path.c_str(), W_OK) != 0) {
      throw std::invalid_argument(option + " " + path + ": cannot write: " + std::strerror(errno));
    }
    return;
  }
  // The folder of the file a link ends at is the one written in.
  const fs::path target(out.path);
  std::error_code ec;
  const fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  if (!fs::exists(folder, ec)) {
    // A relative folder is made (as `-o out/sweep.csv`); a missing absolute one is more likely a
    // typo or a disk that is not mounted, and writing there could fill the wrong file system.
    if (folder.is_absolute()) {
      throw std::invalid_argument(option + " " + path + ": the folder " + folder.string() +
                                  " does not exist (create it first)");
    }
    fs::create_directories(folder, ec);
    if (ec) {
      throw std::invalid_argument(option + " " + path + ": cannot create the folder " +
                                  folder.string() + ": " + ec.message());
    }
  }
  if (!fs::is_directory(folder, ec)) {
    throw std::invalid_argument(option + " " + path + ": " + folder.string() + " is not a folder");
  }
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    throw std::invalid_argument(option + " " + path + ": cannot write in the folder " +
                                folder.string() + ": " + std::strerror(errno));
  }
}

void AtomicWrite(const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::string error;
  if (!WriteFileAtomic(path, write, &error)) throw std::runtime_error(error);
}

bool IsStdout(const std::string& path) {
  OutputTarget t;
  return ResolveOutput(path, &t, nullptr) && t.kind == OutputKind::kDescriptor && t.fd == 1;
}

std::string Num(double v) {
  std::ostringstream s;
  s.precision(8);
  s << v;
  return s.str();
}

}  // namespace rubid::cli
