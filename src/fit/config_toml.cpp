// Reading a fit configuration from TOML (toml11): every key known, every value with its unit,
// errors with the file, the line and the key.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <toml.hpp>

#include "rubid/fit/config.h"
#include "rubid/fit/problem.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

bool Known(const std::string& name) {
  const auto& names = ParameterNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

// Reads one config, throwing std::runtime_error("file:line: key: problem") on the first error.
class Reader {
 public:
  Reader(std::string name, FitConfig* c) : name_(std::move(name)), c_(c) {}

  void Read(const toml::value& root) {
    for (const auto& [key, v] : root.as_table()) {
      if (key == "data") c_->data = Strings(v, key);
      else if (key == "sweeps") c_->sweeps = Strings(v, key);
      else if (key == "heldout") c_->heldout = Strings(v, key);
      else if (key == "laws") Laws(v);
      else if (key == "free") c_->free = Strings(v, key);
      else if (key == "starts") c_->starts = Int(v, key);
      else if (key == "threads") c_->threads = Int(v, key);
      else if (key == "screen_points") c_->screen_points = Int(v, key);
      else if (key == "loss") Loss(v);
      else if (key == "loss_scale") c_->loss_scale = Number(v, key);
      else if (key == "derivatives") Deriv(v);
      else if (key == "rebound_friction") c_->rebound_friction = Bool(v, key);
      else if (key == "orbit_revs") c_->orbit_revs = Int(v, key);
      else if (key == "noise_bias") c_->noise_bias = Bool(v, key);
      else if (key == "noise_bias_draws") c_->noise_bias_draws = Int(v, key);
      else if (key == "replay_spread_draws") c_->replay_spread_draws = Int(v, key);
      else if (key == "replay_spread_perturbation") c_->replay_spread_perturbation = Number(v, key);
      else if (key == "irregular_scatter") c_->irregular_scatter = Number(v, key);
      else if (key == "parameters") Parameters(v);
      else if (key == "features") Features(v);
      else if (key == "simulation") Simulation(v);
      else if (key == "binning") Binning(v);
      else if (key == "bins") Bins(v);
      else if (key == "solver") Solver(v);
      else if (key == "uncertainty") Uncertainty(v);
      else Fail(v, key, "unknown setting (see docs/fit-config.md)");
    }
  }

 private:
  [[noreturn]] void Fail(const toml::value& v, const std::string& key, const std::string& m) {
    throw std::runtime_error(name_ + ":" + std::to_string(v.location().line()) + ": " + key +
                             ": " + m);
  }
  const toml::table& Table(const toml::value& v, const std::string& key) {
    if (!v.is_table()) Fail(v, key, "expected a table");
    return v.as_table();
  }
  std::vector<std::string> Strings(const toml::value& v, const std::string& key) {
    if (!v.is_array()) Fail(v, key, "expected an array of strings");
    std::vector<std::string> out;
    for (const auto& e : v.as_array()) {
      if (!e.is_string()) Fail(e, key, "expected an array of strings");
      out.push_back(e.as_string().str);
    }
    return out;
  }
  int Int(const toml::value& v, const std::string& key) {
    if (!v.is_integer()) Fail(v, key, "expected an integer");
    const auto i = v.as_integer();
    if (i < -1000000000 || i > 1000000000) Fail(v, key, "out of range");
    return static_cast<int>(i);
  }
  double Number(const toml::value& v, const std::string& key) {
    if (v.is_integer()) return static_cast<double>(v.as_integer());
    if (!v.is_floating()) Fail(v, key, "expected a number");
    return v.as_floating();
  }
  bool Bool(const toml::value& v, const std::string& key) {
    if (!v.is_boolean()) Fail(v, key, "expected true or false");
    return v.as_boolean();
  }
  std::string String(const toml::value& v, const std::string& key) {
    if (!v.is_string()) Fail(v, key, "expected a string");
    return v.as_string().str;
  }
  // A number (SI) or a string with a unit of the given dimension.
  double Quantity(const toml::value& v, const std::string& key, const std::string& dimension) {
    if (!v.is_string()) return Number(v, key);
    double out;
    std::string why;
    if (!ParseQuantity(v.as_string().str, dimension, &out, &why)) Fail(v, key, why);
    return out;
  }
  double ParameterValue(const toml::value& v, const std::string& key, const std::string& name) {
    double out;
    std::string why;
    if (v.is_string()) {
      if (!ParseParameterValue(name, v.as_string().str, ShaftK(), &out, &why)) Fail(v, key, why);
      return out;
    }
    return Number(v, key);
  }
  double ShaftK() const {
    const auto it = c_->parameters.find("k");
    return it != c_->parameters.end() && it->second.value ? *it->second.value : Model{}.k;
  }
  void Laws(const toml::value& v) {
    c_->laws.clear();
    for (const std::string& s : Strings(v, "laws")) {
      ContactLaw law;
      if (!ParseLaw(s, &law)) Fail(v, "laws", "unknown law '" + s + "' (piecewise, rebound, hunt-crossley, kelvin-voigt)");
      c_->laws.push_back(law);
    }
  }
  void Loss(const toml::value& v) {
    const std::string s = String(v, "loss");
    if (s == "trivial" || s == "none") c_->loss = LossKind::kTrivial;
    else if (s == "huber") c_->loss = LossKind::kHuber;
    else if (s == "cauchy") c_->loss = LossKind::kCauchy;
    else Fail(v, "loss", "unknown loss '" + s + "' (trivial, huber, cauchy)");
  }
  void Deriv(const toml::value& v) {
    const std::string s = String(v, "derivatives");
    if (s == "automatic") c_->derivatives = Derivatives::kAutomatic;
    else if (s == "numeric") c_->derivatives = Derivatives::kNumeric;
    else Fail(v, "derivatives", "expected \"automatic\" or \"numeric\", not '" + s + "'");
  }
  void Parameters(const toml::value& v) {
    // k first, so that "2000k" means a multiple of the k given in the same file.
    const toml::table& t = Table(v, "parameters");
    std::vector<std::string> order;
    if (t.count("k")) order.push_back("k");
    for (const auto& [name, pv] : t) {
      if (name != "k") order.push_back(name);
    }
    for (const std::string& name : order) {
      const toml::value& pv = t.at(name);
      const std::string key = "parameters." + name;
      if (!Known(name)) Fail(pv, key, "unknown parameter (names: m c k e beta db d Rs Kc mu nu Kh hc_alpha Cc W W_angle)");
      ParameterSetting& p = c_->parameters[name];
      p.in_config = true;
      for (const auto& [field, fv] : Table(pv, key)) {
        const std::string fkey = key + "." + field;
        if (field == "value") {
          p.value = ParameterValue(fv, fkey, name);
          p.value_given = true;
        } else if (field == "lower") {
          p.lower = ParameterValue(fv, fkey, name);
        } else if (field == "upper") {
          p.upper = ParameterValue(fv, fkey, name);
        } else {
          Fail(fv, fkey, "unknown field (value, lower, upper)");
        }
      }
    }
  }
  void Features(const toml::value& v) {
    c_->features.clear();
    const toml::table& t = Table(v, "features");
    for (FeatureId id : AllFeatures()) {  // a canonical order, whatever the file's
      const std::string name(FeatureName(id));
      if (!t.count(name)) continue;
      const toml::value& fv = t.at(name);
      const std::string key = "features." + name;
      FeatureSetting f;
      f.name = name;
      f.floor = DefaultSigmaFloor(name);
      const std::string dim = IsPhase(id) ? "angle" : "length";
      const double to_si = IsPhase(id) ? 180.0 / kPi : 1.0;  // phases are kept in deg
      for (const auto& [field, x] : Table(fv, key)) {
        const std::string fkey = key + "." + field;
        if (field == "weight") {
          f.weight = Number(x, fkey);
        } else if (field == "sigma") {
          if (x.is_string() && x.as_string().str == "auto") {
            f.sigma_auto = true;
          } else {
            f.sigma_auto = false;
            f.sigma = Quantity(x, fkey, dim) * to_si;
          }
        } else if (field == "floor") {
          f.floor = Quantity(x, fkey, dim) * to_si;
        } else {
          Fail(x, fkey, "unknown field (weight, sigma, floor)");
        }
      }
      c_->features.push_back(f);
    }
    for (const auto& [name, fv] : t) {
      FeatureId id;
      if (!FindFeature(name, &id)) {
        Fail(fv, "features." + name, "unknown feature (pp_x pp_y mean_x mean_y amp_1x_x amp_1x_y "
                                     "phase_1x_x phase_1x_y amp_2x_x amp_2x_y amp_half_x amp_half_y)");
      }
    }
  }
  void Simulation(const toml::value& v) {
    ForwardOptions& f = c_->forward;
    for (const auto& [field, x] : Table(v, "simulation")) {
      const std::string key = "simulation." + field;
      if (field == "start_state") {
        const std::string s = String(x, key);
        if (s == "linear") f.start = StartState::kLinear;
        else if (s == "rest") f.start = StartState::kRest;
        else if (s == "measured") f.start = StartState::kMeasured;
        else Fail(x, key, "expected \"measured\", \"linear\" or \"rest\"");
      } else if (field == "settle_revs") f.settle_revs = Int(x, key);
      else if (field == "samples_per_rev") f.samples_per_rev = Int(x, key);
      else if (field == "rtol") f.integrator.rtol = Number(x, key);
      else if (field == "atol_position") f.integrator.atol_position = Quantity(x, key, "length");
      else if (field == "atol_velocity") f.integrator.atol_velocity = Number(x, key);
      else if (field == "max_step_revs") f.integrator.max_step_revs = Number(x, key);
      else if (field == "max_steps_per_rev") f.integrator.max_steps_per_rev = Int(x, key);
      else if (field == "max_events_per_rev") f.integrator.max_events_per_rev = Int(x, key);
      else if (field == "closed_form") f.integrator.closed_form = Bool(x, key);
      else if (field == "smooth_marks_revs") f.smooth_marks_revs = Int(x, key);
      else if (field == "marks") {
        if (!ParseMarkSource(String(x, key), &f.marks))
          Fail(x, key, "expected \"spline\", \"local-quadratic\" or \"detected\"");
      }
      else if (field == "sensitivity_limit") f.sensitivity_limit = Number(x, key);
      else if (field == "shooting") {
        if (!ParseShooting(String(x, key), &f.shooting)) Fail(x, key, "expected \"off\", \"bins\" or \"polish\"");
      }
      else if (field == "shooting_lead_revs") f.shooting_lead_revs = Int(x, key);
      else if (field == "shooting_tolerance") f.shooting_tolerance = Number(x, key);
      else Fail(x, key, "unknown setting");
    }
  }
  void Binning(const toml::value& v) {
    for (const auto& [field, x] : Table(v, "binning")) {
      const std::string key = "binning." + field;
      if (field == "speed_smoothing_revs") c_->speed_smoothing_revs = Int(x, key);
      else if (field == "min_revs_per_bin") c_->min_revs_per_bin = Int(x, key);
      else Fail(x, key, "unknown setting");
    }
  }
  SpeedInterval Interval(const toml::value& v, const std::string& key, bool* single) {
    SpeedInterval out;
    std::string why;
    if (v.is_array() && v.as_array().size() == 2) {  // [lo, hi]: numbers (rpm) or "1200rpm"
      *single = false;
      double w[2];
      for (int i = 0; i < 2; ++i) {  // a bare number is rpm
        const toml::value& e = v.as_array()[i];
        w[i] = e.is_string() ? RadPerSecToRpm(Quantity(e, key, "speed")) : Number(e, key);
      }
      if (!(w[0] <= w[1])) Fail(v, key, "the lower speed exceeds the upper");
      return {w[0], w[1]};
    }
    if (v.is_integer() || v.is_floating()) {
      *single = true;
      const double rpm = Number(v, key);
      return {rpm, rpm};
    }
    if (!ParseSpeedInterval(String(v, key), &out, single, &why)) Fail(v, key, why);
    return out;
  }
  void BinChoice(const toml::value& v, const std::string& field, const std::string& key,
                 SweepBinChoice* c) {
    bool single = false;
    if (field == "speed_range") {
      c->range = Interval(v, key, &single);
      if (single) Fail(v, key, "expected a range LO:HI (rpm), e.g. \"1200:2000\" or [1200, 2000]");
    } else if (field == "exclude") {
      if (!v.is_array()) Fail(v, key, "expected an array of speeds or ranges (rpm)");
      for (const toml::value& e : v.as_array()) {
        c->exclude.push_back(Interval(e, key, &single));
        c->exclude_single.push_back(single);
      }
    } else {
      Fail(v, key, "unknown setting");
    }
  }
  void Bins(const toml::value& v) {
    BinSelectionSettings& b = c_->bins;
    for (const auto& [field, x] : Table(v, "bins")) {
      const std::string key = "bins." + field;
      if (field == "speed_range" || field == "exclude") BinChoice(x, field, key, &b.all);
      else if (field == "non_stationary") {
        if (!ParseNonStationary(String(x, key), &b.non_stationary))
          Fail(x, key, "expected \"keep\", \"downweight\" or \"exclude\"");
      } else if (field == "downweight_sigma") b.downweight_sigma = Number(x, key);
      else if (field == "transient_decay_times") b.transient_decay_times = Number(x, key);
      else if (field == "trend_sigmas") b.trend_sigmas = Number(x, key);
      else if (field == "trend_fraction") b.trend_fraction = Number(x, key);
      else if (field == "spike_sigmas") b.spike_sigmas = Number(x, key);
      else if (field == "dwell_rate_fraction") b.dwell_rate_fraction = Number(x, key);
      else if (field == "dwell_revs") b.dwell_revs = Int(x, key);
      else if (field == "sweeps") {
        for (const auto& [name, sv] : Table(x, key)) {
          for (const auto& [f2, y] : Table(sv, key + "." + name)) {
            BinChoice(y, f2, key + "." + name + "." + f2, &b.per_sweep[name]);
          }
        }
      } else Fail(x, key, "unknown setting");
    }
  }
  void Solver(const toml::value& v) {
    SolverSettings& s = c_->solver;
    for (const auto& [field, x] : Table(v, "solver")) {
      const std::string key = "solver." + field;
      if (field == "max_iterations") s.max_iterations = Int(x, key);
      else if (field == "start_iterations") s.start_iterations = Int(x, key);
      else if (field == "contact_scan_points") s.contact_scan_points = Int(x, key);
      else if (field == "contact_scan_margin") s.contact_scan_margin = Number(x, key);
      else if (field == "contact_scan_restarts") s.contact_scan_restarts = Int(x, key);
      else if (field == "rescue_points") s.rescue_points = Int(x, key);
      else if (field == "rescue_starts") s.rescue_starts = Int(x, key);
      else if (field == "rescue_iterations") s.rescue_iterations = Int(x, key);
      else if (field == "cross_law_ratio") s.cross_law_ratio = Number(x, key);
      else if (field == "function_tolerance") s.function_tolerance = Number(x, key);
      else if (field == "gradient_tolerance") s.gradient_tolerance = Number(x, key);
      else if (field == "parameter_tolerance") s.parameter_tolerance = Number(x, key);
      else if (field == "initial_trust_region_radius") s.initial_trust_region_radius = Number(x, key);
      else if (field == "bounds_line_search") s.bounds_line_search = Bool(x, key);
      else Fail(x, key, "unknown setting");
    }
  }
  void Uncertainty(const toml::value& v) {
    UncertaintySettings& u = c_->uncertainty;
    for (const auto& [field, x] : Table(v, "uncertainty")) {
      const std::string key = "uncertainty." + field;
      if (field == "scale_by_residual") u.scale_by_residual = Bool(x, key);
      else if (field == "max_rms") u.max_rms = Number(x, key);
      else if (field == "max_relative_stderr") u.max_relative_stderr = Number(x, key);
      else if (field == "null_space_tolerance") u.null_space_tolerance = Number(x, key);
      else if (field == "null_space_share") u.null_space_share = Number(x, key);
      else if (field == "bound_tolerance") u.bound_tolerance = Number(x, key);
      else if (field == "profile") u.profile = Strings(x, key);
      else if (field == "profile_threshold") u.profile_threshold = Number(x, key);
      else if (field == "profile_max_steps") u.profile_max_steps = Int(x, key);
      else if (field == "profile_max_iterations") u.profile_max_iterations = Int(x, key);
      else if (field == "profile_refine") u.profile_refine = Int(x, key);
      else if (field == "profile_restarts") u.profile_restarts = Int(x, key);
      else if (field == "profile_scan") u.profile_scan = Int(x, key);
      else if (field == "profile_local_scan") u.profile_local_scan = Int(x, key);
      else if (field == "profile_local_span") u.profile_local_span = Number(x, key);
      else if (field == "profile_own_spread") u.profile_own_spread = Bool(x, key);
      else Fail(x, key, "unknown setting");
    }
  }

  std::string name_;
  FitConfig* c_;
};

bool ParseStream(std::istream& is, const std::string& name, FitConfig* config, std::string* error) {
  FitConfig c = DefaultFitConfig();
  c.source = name;
  try {
    const toml::value root = toml::parse(is, name);
    Reader(name, &c).Read(root);
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  *config = std::move(c);
  return true;
}

}  // namespace

bool ParseFitConfig(const std::string& text, const std::string& name, FitConfig* config,
                    std::string* error) {
  std::istringstream is(text);
  return ParseStream(is, name, config, error);
}

bool LoadBuiltinFitConfig(FitConfig* config, std::string* error) {
  return ParseFitConfig(std::string(BuiltinFitConfigText()), "built-in fits/rk4.toml", config,
                        error);
}

bool LoadFitConfig(const std::string& path, FitConfig* config, std::string* error) {
  namespace fs = std::filesystem;
  std::ifstream is(path, std::ios::binary);
  if (!is) {
    *error = path + ": cannot open the fit configuration";
    return false;
  }
  if (!ParseStream(is, path, config, error)) return false;
  // Data paths are relative to the config file.
  const fs::path dir = fs::path(path).parent_path();
  for (std::string& d : config->data) {
    if (fs::path(d).is_relative()) d = (dir / d).lexically_normal().string();
  }
  return true;
}

}  // namespace rubid
