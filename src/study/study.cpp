// Reading a study file (toml11) and generating its ordered task list.
#include "rubid/study/study.h"

#include <gsl/gsl_qrng.h>
#include <glob.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <toml.hpp>
#include <tuple>

#include "rubid/util/units.h"

namespace rubid {
namespace {

namespace fs = std::filesystem;

// A design axis: the name and the SI values the tasks take (grid), or the range (Sobol).
struct Axis {
  std::string name;
  std::vector<double> values;  // grid
  std::vector<std::string> texts;  // grid, as written (labels)
  double lower = 0, upper = 0;     // sobol, SI
  bool log = false;
};

class Reader {
 public:
  Reader(std::string name, std::string base_dir, Study* s)
      : name_(std::move(name)), base_(std::move(base_dir)), s_(s) {}

  void Read(const toml::value& root) {
    if (!root.contains("kind")) throw std::runtime_error(name_ + ": kind: missing (\"sweep\" or \"fit\")");
    const std::string kind = Str(root.at("kind"), "kind");
    if (kind == "sweep") s_->kind = StudyKind::kSweep;
    else if (kind == "fit") s_->kind = StudyKind::kFit;
    else if (kind == "synthetic-fit") s_->kind = StudyKind::kSyntheticFit;
    else Fail(root.at("kind"), "kind", "'" + kind + "': expected \"sweep\", \"fit\" or \"synthetic-fit\"");
    const bool synthetic = s_->kind == StudyKind::kSyntheticFit;
    for (const auto& [key, v] : root.as_table()) {
      if (key == "kind") continue;
      const bool sweep = s_->kind == StudyKind::kSweep;
      const bool truths = sweep || synthetic;  // a design over model parameters
      const bool fits = !sweep;
      if (truths && key == "law") Law(v);
      else if (key == "set") sets_ = Strings(v, key), sets_at_ = &v;
      else if (sweep && key == "speeds") Speeds(v);
      else if (truths && key == "grid") Grid(v);
      else if (truths && key == "sobol") Sobol(v);
      else if (synthetic && key == "synth") Synth(v);
      else if (synthetic && key == "seeds") Seeds(v);
      else if (fits && key == "config") config_ = Str(v, key), config_at_ = &v;
      else if (s_->kind == StudyKind::kFit && key == "data") data_ = Strings(v, key), data_at_ = &v;
      else if (fits && key == "laws") overrides_.laws = Str(v, key);
      else if (fits && key == "free") overrides_.free = Str(v, key);
      else if (fits && key == "starts") overrides_.starts = Int(v, key);
      else if (fits && key == "profile") profile_ = Names(v, key), s_->profile_set = true;
      else Fail(v, key, "unknown setting for kind \"" + kind + "\" (see docs/studies.md)");
    }
    if (s_->kind == StudyKind::kSweep) {
      MakeSweepTasks(root);
    } else if (s_->kind == StudyKind::kFit) {
      LoadFitConfigPart();
      MakeFitTasks(root);
    } else {
      if (s_->generating.empty()) s_->generating = {s_->base.law};
      if (overrides_.laws.empty()) {
        for (ContactLaw l : s_->generating)
          overrides_.laws += (overrides_.laws.empty() ? "" : ",") + std::string(LawName(l));
      }
      MakeSweepTasks(root);
      LoadFitConfigPart();
      MakeSyntheticTasks();
    }
  }

 private:
  [[noreturn]] void Fail(const toml::value& v, const std::string& key, const std::string& m) const {
    throw std::runtime_error(name_ + ":" + std::to_string(v.location().line()) + ": " + key + ": " + m);
  }
  std::string Str(const toml::value& v, const std::string& key) const {
    if (!v.is_string()) Fail(v, key, "expected a string");
    return v.as_string().str;
  }
  long Int(const toml::value& v, const std::string& key) const {
    if (!v.is_integer()) Fail(v, key, "expected an integer");
    return static_cast<long>(v.as_integer());
  }
  double Num(const toml::value& v, const std::string& key) const {
    if (v.is_integer()) return static_cast<double>(v.as_integer());
    if (!v.is_floating()) Fail(v, key, "expected a number");
    return v.as_floating();
  }
  // A parameter value: a string with its unit ("36um", "2000k") or a bare SI number.
  std::string ValueText(const toml::value& v, const std::string& key) const {
    if (v.is_string()) return v.as_string().str;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", Num(v, key));
    return buf;
  }
  std::vector<std::string> Strings(const toml::value& v, const std::string& key) const {
    if (v.is_string()) return {v.as_string().str};
    if (!v.is_array()) Fail(v, key, "expected a string or an array of strings");
    std::vector<std::string> out;
    for (const auto& e : v.as_array()) out.push_back(Str(e, key));
    return out;
  }
  // An array of strings, empty allowed (profile = []).
  std::vector<std::string> Names(const toml::value& v, const std::string& key) const {
    if (!v.is_array()) Fail(v, key, "expected an array of parameter names");
    std::vector<std::string> out;
    for (const auto& e : v.as_array()) {
      out.push_back(Str(e, key));
      const auto& known = ParameterNames();
      if (std::find(known.begin(), known.end(), out.back()) == known.end())
        Fail(e, key, "'" + out.back() + "': unknown parameter");
    }
    return out;
  }
  double Parameter(const toml::value& at, const std::string& key, const std::string& name,
                   const std::string& text) const {
    AssignmentRules rules;
    rules.law = RulesLaw();
    rules.k = s_->base.k;
    ParameterAssignment a;
    std::string why;
    if (!ParseParameterAssignment(name + "=" + text, rules, &a, &why)) Fail(at, key, why);
    if (a.name == "rebound_friction") Fail(at, key, "rebound_friction cannot be a design axis");
    return a.value;
  }

  // law = "piecewise", or (synthetic-fit) a list of generating laws, each truth made with each.
  void Law(const toml::value& v) {
    const bool list = v.is_array() && s_->kind == StudyKind::kSyntheticFit;
    if (list && v.as_array().empty()) Fail(v, "law", "expected at least one law");
    s_->generating.clear();
    for (const toml::value& e : list ? v.as_array() : std::vector<toml::value>{v}) {
      const std::string law = Str(e, "law");
      ContactLaw l;
      if (!ParseLaw(law, &l))
        Fail(e, "law", "'" + law + "': unknown (piecewise, rebound, hunt-crossley, kelvin-voigt)");
      if (std::find(s_->generating.begin(), s_->generating.end(), l) != s_->generating.end())
        Fail(e, "law", "'" + law + "' is given twice");
      s_->generating.push_back(l);
    }
    s_->base.law = s_->generating.front();
  }

  // Several generating laws: a value is accepted when any model has the parameter (the others
  // ignore it: a Hunt-Crossley truth keeps K_c unused).
  std::optional<ContactLaw> RulesLaw() const {
    if (s_->generating.size() > 1) return std::nullopt;
    return s_->base.law;
  }

  void Speeds(const toml::value& t) {
    if (!t.is_table()) Fail(t, "speeds", "expected a table");
    for (const auto& [key, v] : t.as_table()) {
      const std::string k = "speeds." + key;
      if (key == "from_rpm") s_->speeds.from_rpm = Num(v, k);
      else if (key == "to_rpm") s_->speeds.to_rpm = Num(v, k);
      else if (key == "step_rpm") s_->speeds.step_rpm = Num(v, k);
      else if (key == "direction") s_->speeds.direction = Str(v, k);
      else if (key == "settle_revs") s_->sweep.settle_revs = static_cast<int>(Int(v, k));
      else if (key == "measure_revs") s_->sweep.measure_revs = static_cast<int>(Int(v, k));
      else if (key == "samples_per_rev") s_->sweep.samples_per_rev = static_cast<int>(Int(v, k));
      else if (key == "rtol") s_->sweep.integrator.rtol = Num(v, k);
      else Fail(v, k, "unknown setting (from_rpm, to_rpm, step_rpm, direction, settle_revs, "
                      "measure_revs, samples_per_rev, rtol)");
    }
    std::string why;
    if (!s_->speeds.IsValid(&why) || !s_->sweep.IsValid(&why)) Fail(t, "speeds", why);
  }

  void Grid(const toml::value& v) {
    if (!v.is_array()) Fail(v, "grid", "expected [[grid]] tables (name, values)");
    for (const auto& g : v.as_array()) {
      if (!g.is_table() || !g.contains("name") || !g.contains("values"))
        Fail(g, "grid", "each [[grid]] needs name and values");
      Axis a;
      a.name = Str(g.at("name"), "grid.name");
      const auto& vals = g.at("values");
      if (!vals.is_array() || vals.as_array().empty()) Fail(vals, "grid.values", "expected a non-empty array");
      for (const auto& x : vals.as_array()) a.texts.push_back(ValueText(x, "grid.values"));
      grid_.push_back(a);
      grid_at_.push_back(&g);
    }
  }

  void Sobol(const toml::value& t) {
    if (!t.is_table()) Fail(t, "sobol", "expected a table (points, [[sobol.range]])");
    for (const auto& [key, v] : t.as_table()) {
      if (key == "points") sobol_points_ = Int(v, "sobol.points");
      else if (key == "skip") sobol_skip_ = Int(v, "sobol.skip");
      else if (key == "range") {
        if (!v.is_array()) Fail(v, "sobol.range", "expected [[sobol.range]] tables");
        for (const auto& r : v.as_array()) {
          if (!r.is_table() || !r.contains("name") || !r.contains("lower") || !r.contains("upper"))
            Fail(r, "sobol.range", "each [[sobol.range]] needs name, lower and upper");
          Axis a;
          a.name = Str(r.at("name"), "sobol.range.name");
          a.texts = {ValueText(r.at("lower"), "sobol.range.lower"),
                     ValueText(r.at("upper"), "sobol.range.upper")};
          if (r.contains("log")) {
            if (!r.at("log").is_boolean()) Fail(r.at("log"), "sobol.range.log", "expected true or false");
            a.log = r.at("log").as_boolean();
          }
          sobol_.push_back(a);
          sobol_at_.push_back(&r);
        }
      } else Fail(v, "sobol." + key, "unknown setting (points, skip, [[sobol.range]])");
    }
    if (sobol_points_ < 1 || sobol_points_ > 1000000) Fail(t, "sobol.points", "must be in [1, 1000000]");
    if (sobol_skip_ < 0) Fail(t, "sobol.skip", "must be >= 0");
    if (sobol_.empty() || sobol_.size() > 40) Fail(t, "sobol.range", "give 1 to 40 ranges");
  }

  // The record of each truth, as rubid synth makes it (studies/calibration's DAQ-like defaults).
  void Synth(const toml::value& t) {
    if (!t.is_table()) Fail(t, "synth", "expected a table");
    SynthOptions& o = s_->synth;
    for (const auto& [key, v] : t.as_table()) {
      const std::string k = "synth." + key;
      std::string why;
      if (key == "from_rpm") o.from_rpm = Num(v, k);
      else if (key == "to_rpm") o.to_rpm = Num(v, k);
      else if (key == "rate_rpm_per_s") o.rate_rpm_per_s = Num(v, k);
      else if (key == "sample_rate_hz") o.sample_rate_hz = Num(v, k);
      else if (key == "noise") {
        if (!ParseQuantity(ValueText(v, k), "length", &o.noise_m, &why)) Fail(v, k, why);
      } else if (key == "dwell_s") o.dwell_s = Num(v, k);
      else if (key == "record_start_s") o.record_start_s = Num(v, k);
      else if (key == "probe_angles_deg") ProbeAngles(v, k, &o);
      else if (key == "spike_rate_per_s") o.spike_rate_per_s = Num(v, k);
      else if (key == "spike") {
        if (!ParseQuantity(ValueText(v, k), "length", &o.spike_m, &why)) Fail(v, k, why);
      } else if (key == "drop_pulses") o.drop_pulses = Num(v, k);
      else if (key == "runout") {
        if (!ParseQuantity(ValueText(v, k), "length", &o.runout_m, &why)) Fail(v, k, why);
      } else if (key == "settle_revs") o.settle_revs = static_cast<int>(Int(v, k));
      else if (key == "alternate") {
        if (!v.is_boolean()) Fail(v, k, "expected true or false");
        s_->directions = v.as_boolean() ? StudyDirections::kAlternate : StudyDirections::kUp;
      } else if (key == "directions") {
        const std::string x = Str(v, k);
        if (x == "alternate") s_->directions = StudyDirections::kAlternate;
        else if (x == "up") s_->directions = StudyDirections::kUp;
        else if (x == "down") s_->directions = StudyDirections::kDown;
        else if (x == "both") s_->directions = StudyDirections::kBoth;
        else Fail(v, k, "'" + x + "': expected alternate, up, down or both");
      } else if (key == "keyphasor") {
        const std::string x = Str(v, k);
        if (x == "notch") o.keyphasor = SynthKeyphasor::kNotch;
        else if (x == "ttl") o.keyphasor = SynthKeyphasor::kTtl;
        else Fail(v, k, "'" + x + "': expected notch or ttl");
      } else if (key == "start") {
        const std::string x = Str(v, k);
        if (x == "settled") o.start = SynthStart::kSettled;
        else if (x == "rest") o.start = SynthStart::kRest;
        else if (x == "rub") o.start = SynthStart::kRub;
        else Fail(v, k, "'" + x + "': expected settled, rest or rub");
      } else Fail(v, k, "unknown setting (from_rpm, to_rpm, rate_rpm_per_s, sample_rate_hz, noise, "
                        "keyphasor, start, dwell_s, record_start_s, settle_revs, probe_angles_deg, "
                        "spike_rate_per_s, spike, drop_pulses, runout, directions, alternate)");
    }
    std::string why;
    SynthOptions check = o;
    check.model = s_->base;
    if (!check.IsValid(&why)) Fail(t, "synth", why);
  }

  // probe_angles_deg = [45, -45]: the probe axes the record is seen along (and imported with).
  void ProbeAngles(const toml::value& v, const std::string& k, SynthOptions* o) {
    if (!v.is_array() || v.as_array().size() != 2) Fail(v, k, "expected [x_deg, y_deg]");
    o->probe_angle_x_deg = Num(v.as_array()[0], k);
    o->probe_angle_y_deg = Num(v.as_array()[1], k);
  }

  // seeds = 30 (seeds 1..30) or an array of seeds.
  void Seeds(const toml::value& v) {
    seeds_.clear();
    if (v.is_integer()) {
      if (v.as_integer() < 1 || v.as_integer() > 100000) Fail(v, "seeds", "a count in [1, 100000]");
      for (long i = 1; i <= v.as_integer(); ++i) seeds_.push_back(static_cast<std::uint64_t>(i));
      return;
    }
    if (!v.is_array() || v.as_array().empty()) Fail(v, "seeds", "expected a count or an array of seeds");
    for (const auto& e : v.as_array()) {
      if (!e.is_integer() || e.as_integer() < 0) Fail(e, "seeds", "expected integers >= 0");
      seeds_.push_back(static_cast<std::uint64_t>(e.as_integer()));
    }
  }

  // Every generating law with every truth with every seed, laws slowest, then truths.
  void MakeSyntheticTasks() {
    std::vector<StudyTask> truths;
    truths.swap(s_->tasks);
    const bool several = s_->generating.size() > 1;
    for (ContactLaw law : s_->generating) {
      const std::string prefix = several ? "law=" + std::string(LawName(law)) + " " : std::string();
      for (const auto& t : truths) {
        for (std::uint64_t seed : seeds_) {
          StudyTask x = t;
          x.seed = seed;
          x.law = law;
          x.label = prefix + (t.label == "base" ? std::string() : t.label + " ") + "seed=" + std::to_string(seed);
          AddTask(x);
        }
      }
    }
  }

  // Fixed settings first (k before the rest: "Kc=2000k" is a multiple of the k given), then
  // the axes' values, parsed against that model.
  void MakeSweepTasks(const toml::value& root) {
    std::vector<std::string> sets = sets_;
    std::stable_partition(sets.begin(), sets.end(), [](const std::string& s) { return s.rfind("k=", 0) == 0; });
    for (const auto& text : sets) {
      AssignmentRules rules;
      rules.law = RulesLaw();
      rules.k = s_->base.k;
      ParameterAssignment a;
      std::string why;
      if (!ParseParameterAssignment(text, rules, &a, &why)) Fail(*sets_at_, "set", "'" + text + "': " + why);
      if (a.name == "rebound_friction") s_->base.rebound_friction = a.value != 0.0;
      else *FindParameter(s_->base, a.name) = a.value;
    }
    std::string why;
    if (!s_->base.IsValid(&why)) Fail(sets_at_ ? *sets_at_ : root, "set", why);
    std::vector<std::string> names;
    for (size_t i = 0; i < grid_.size(); ++i) {
      for (const auto& t : grid_[i].texts) grid_[i].values.push_back(Parameter(*grid_at_[i], "grid.values", grid_[i].name, t));
      names.push_back(grid_[i].name);
    }
    for (size_t i = 0; i < sobol_.size(); ++i) {
      Axis& a = sobol_[i];
      a.lower = Parameter(*sobol_at_[i], "sobol.range.lower", a.name, a.texts[0]);
      a.upper = Parameter(*sobol_at_[i], "sobol.range.upper", a.name, a.texts[1]);
      if (!(a.upper > a.lower)) Fail(*sobol_at_[i], "sobol.range", a.name + ": upper must exceed lower");
      if (a.log && !(a.lower > 0)) Fail(*sobol_at_[i], "sobol.range", a.name + ": log needs lower > 0");
      names.push_back(a.name);
    }
    for (size_t i = 0; i < names.size(); ++i) {
      for (size_t j = 0; j < i; ++j) {
        if (names[i] == names[j]) throw std::runtime_error(name_ + ": " + names[i] + " is on two design axes");
      }
      for (const auto& s : sets_) {
        if (s.substr(0, s.find('=')) == names[i])
          throw std::runtime_error(name_ + ": " + names[i] + " is both set ('" + s + "') and a design axis");
      }
    }
    const auto points = SobolPoints();
    // Grid row-major (the first [[grid]] slowest), each grid cell with every Sobol point.
    size_t cells = 1;
    for (const auto& a : grid_) cells *= a.values.size();
    if (cells * std::max<size_t>(points.size(), 1) > 10000000)
      throw std::runtime_error(name_ + ": more than 1e7 tasks");
    for (size_t c = 0; c < cells; ++c) {
      StudyTask base;
      size_t rest = c;
      std::vector<size_t> pick(grid_.size());
      for (size_t i = grid_.size(); i-- > 0;) {
        pick[i] = rest % grid_[i].values.size();
        rest /= grid_[i].values.size();
      }
      for (size_t i = 0; i < grid_.size(); ++i) {
        base.set.emplace_back(grid_[i].name, grid_[i].values[pick[i]]);
        base.label += (base.label.empty() ? "" : " ") + grid_[i].name + "=" + grid_[i].texts[pick[i]];
      }
      if (points.empty()) {
        AddTask(base);
        continue;
      }
      for (size_t p = 0; p < points.size(); ++p) {
        StudyTask t = base;
        for (size_t i = 0; i < sobol_.size(); ++i) t.set.emplace_back(sobol_[i].name, points[p][i]);
        t.label += (t.label.empty() ? "" : " ") + std::string("sobol#") + std::to_string(p + sobol_skip_);
        AddTask(t);
      }
    }
  }

  std::vector<std::vector<double>> SobolPoints() const {
    std::vector<std::vector<double>> out;
    if (sobol_.empty()) return out;
    std::unique_ptr<gsl_qrng, void (*)(gsl_qrng*)> q(
        gsl_qrng_alloc(gsl_qrng_sobol, static_cast<unsigned>(sobol_.size())), gsl_qrng_free);
    std::vector<double> u(sobol_.size());
    for (long i = 0; i < sobol_skip_; ++i) gsl_qrng_get(q.get(), u.data());
    for (long p = 0; p < sobol_points_; ++p) {
      gsl_qrng_get(q.get(), u.data());
      std::vector<double> x(sobol_.size());
      for (size_t i = 0; i < sobol_.size(); ++i) {
        const Axis& a = sobol_[i];
        x[i] = a.log ? std::exp(std::log(a.lower) + u[i] * (std::log(a.upper) - std::log(a.lower)))
                     : a.lower + u[i] * (a.upper - a.lower);
      }
      out.push_back(x);
    }
    return out;
  }

  void AddTask(StudyTask t) {
    t.index = static_cast<int>(s_->tasks.size());
    if (t.label.empty()) t.label = "base";
    s_->tasks.push_back(std::move(t));
  }

  std::string Resolve(const std::string& p) const {
    if (p.empty() || fs::path(p).is_absolute()) return p;
    return (fs::path(base_) / p).lexically_normal().string();
  }

  // A folder: its *.h5; otherwise a glob (sorted); a plain path stands for itself.
  void LoadFitConfigPart() {
    std::string why;
    if (config_.empty()) {
      if (!LoadBuiltinFitConfig(&s_->fit, &why)) throw std::runtime_error(why);
      s_->fit_config_text = std::string(BuiltinFitConfigText());
    } else {
      const std::string path = Resolve(config_);
      std::ifstream in(path);
      if (!in) Fail(*config_at_, "config", path + ": cannot open the fit config");
      std::stringstream ss;
      ss << in.rdbuf();
      s_->fit_config_text = ss.str();
      if (!LoadFitConfig(path, &s_->fit, &why)) throw std::runtime_error(why);
    }
    // A fit study's set = [...] are the config's values; a synthetic one's are the truths.
    if (s_->kind == StudyKind::kFit) overrides_.sets = sets_;
    if (!ApplyOverrides(overrides_, &s_->fit, &why)) throw std::runtime_error(name_ + ": " + why);
    if (s_->profile_set) s_->fit.uncertainty.profile = profile_;
    IgnoreUnusedParameters(&s_->fit, overrides_.free.empty());
    s_->fit.threads = 1;  // the study runs tasks in parallel, each fit on one thread
    s_->fit.data = {};
  }

  void MakeFitTasks(const toml::value& root) {
    if (!data_at_) throw std::runtime_error(name_ + ": data: missing (a folder or glob of stores)");
    for (const auto& d : data_) {
      const std::string p = Resolve(d);
      std::vector<std::string> found;
      std::error_code ec;
      if (fs::is_directory(p, ec)) {
        for (const auto& e : fs::directory_iterator(p, ec)) {
          if (e.path().extension() == ".h5") found.push_back(e.path().lexically_normal().string());
        }
        std::sort(found.begin(), found.end());
      } else {
        glob_t g{};
        if (::glob(p.c_str(), 0, nullptr, &g) == 0) {
          for (size_t i = 0; i < g.gl_pathc; ++i) found.push_back(g.gl_pathv[i]);
        }
        globfree(&g);
      }
      if (found.empty()) Fail(*data_at_, "data", "'" + d + "' (" + p + "): no stores found");
      for (auto& f : found) {
        StudyTask t;
        t.store = f;
        t.label = f;
        AddTask(t);
      }
    }
    (void)root;
  }

  std::string name_, base_;
  Study* s_;
  std::vector<std::string> sets_;
  const toml::value* sets_at_ = nullptr;
  std::vector<Axis> grid_, sobol_;
  std::vector<const toml::value*> grid_at_, sobol_at_;
  long sobol_points_ = 0, sobol_skip_ = 0;
  std::string config_;
  const toml::value* config_at_ = nullptr;
  std::vector<std::string> data_;
  const toml::value* data_at_ = nullptr;
  std::vector<std::uint64_t> seeds_ = {1};
  FitOverrides overrides_;
  std::vector<std::string> profile_;
};

void Mix(std::uint64_t* h, const std::string& s) {
  for (unsigned char c : s) {
    *h ^= c;
    *h *= 1099511628211ULL;
  }
  *h ^= 0xff;  // field separator
  *h *= 1099511628211ULL;
}

std::string Exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%a", v);
  return buf;
}

}  // namespace

std::vector<double> StudySpeeds::Up() const {
  const double lo = std::min(from_rpm, to_rpm), hi = std::max(from_rpm, to_rpm);
  std::vector<double> v;
  const int n = static_cast<int>(std::floor((hi - lo) / step_rpm + 1e-9));
  for (int i = 0; i <= n; ++i) v.push_back(lo + step_rpm * i);
  return v;
}

bool StudySpeeds::IsValid(std::string* why) const {
  auto no = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(std::isfinite(from_rpm) && from_rpm > 0)) return no("from_rpm: must be a finite speed > 0 rpm");
  if (!(std::isfinite(to_rpm) && to_rpm > 0)) return no("to_rpm: must be a finite speed > 0 rpm");
  if (!(std::isfinite(step_rpm) && step_rpm > 0)) return no("step_rpm: must be > 0 rpm");
  if (std::abs(to_rpm - from_rpm) / step_rpm > 100000) return no("more than 100000 speeds");
  if (direction != "up" && direction != "down" && direction != "both")
    return no("direction '" + direction + "': expected up, down or both");
  return true;
}

bool ParseStudy(const std::string& text, const std::string& name, const std::string& base_dir,
                Study* study, std::string* error) {
  try {
    std::istringstream in(text);
    const toml::value root = toml::parse(in, name);
    Study s;
    s.source = name;
    s.sweep.settle_revs = 50;
    s.sweep.measure_revs = 24;
    Reader(name, base_dir, &s).Read(root);
    if (s.tasks.empty()) throw std::runtime_error(name + ": no tasks");
    s.hash = TaskListHash(s);
    *study = std::move(s);
    return true;
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
}

bool LoadStudy(const std::string& path, Study* study, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = path + ": cannot open the study file";
    return false;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseStudy(ss.str(), path, fs::path(path).parent_path().string(), study, error);
}

std::uint64_t TaskListHash(const Study& s) {
  std::uint64_t h = 1469598103934665603ULL;
  Mix(&h, "rubid-study-1");
  Mix(&h, s.kind == StudyKind::kSweep ? "sweep" : s.kind == StudyKind::kFit ? "fit" : "synthetic-fit");
  if (s.kind != StudyKind::kFit) {
    Mix(&h, std::string(LawName(s.base.law)));
    Mix(&h, s.base.rebound_friction ? "friction" : "no-friction");
    for (const auto& n : ParameterNames()) Mix(&h, n + "=" + Exact(*FindParameter(const_cast<Model&>(s.base), n)));
    for (double v : s.speeds.Up()) Mix(&h, Exact(v));
    Mix(&h, s.speeds.direction);
    Mix(&h, std::to_string(s.sweep.settle_revs) + "," + std::to_string(s.sweep.measure_revs) + "," +
                std::to_string(s.sweep.samples_per_rev) + "," + Exact(s.sweep.integrator.rtol));
  }
  if (s.kind == StudyKind::kSyntheticFit) {
    const SynthOptions& o = s.synth;
    for (double v : {o.from_rpm, o.to_rpm, o.rate_rpm_per_s, o.sample_rate_hz, o.noise_m, o.dwell_s})
      Mix(&h, Exact(v));
    Mix(&h, std::to_string(static_cast<int>(o.keyphasor)) + "," + std::to_string(static_cast<int>(o.start)) +
                "," + std::to_string(o.settle_revs) + "," + std::string(StudyDirectionsName(s.directions)));
    // The DAQ's imperfections only when asked for, so that the hashes of studies without them stay.
    const SynthOptions plain;
    for (auto [name, v, v0] : {std::tuple{"record_start_s", o.record_start_s, plain.record_start_s},
                               {"probe_x", o.probe_angle_x_deg, plain.probe_angle_x_deg},
                               {"probe_y", o.probe_angle_y_deg, plain.probe_angle_y_deg},
                               {"spike_rate", o.spike_rate_per_s, plain.spike_rate_per_s},
                               {"spike", o.spike_m, plain.spike_m},
                               {"drop", o.drop_pulses, plain.drop_pulses},
                               {"runout", o.runout_m, plain.runout_m}})
      if (v != v0) Mix(&h, std::string(name) + "=" + Exact(v));
  }
  if (s.kind != StudyKind::kSweep) {
    Mix(&h, s.fit_config_text);
    std::string laws;
    for (auto l : s.fit.laws) laws += std::string(LawName(l)) + ",";
    Mix(&h, laws);
    std::string free;
    for (const auto& f : s.fit.free) free += f + ",";
    Mix(&h, free);
    Mix(&h, std::to_string(s.fit.starts));
    if (s.profile_set) {  // only then, so that the hashes of studies without the key stay
      std::string profile = "profile:";
      for (const auto& p : s.fit.uncertainty.profile) profile += p + ",";
      Mix(&h, profile);
    }
  }
  for (const auto& t : s.tasks) {
    Mix(&h, std::to_string(t.index) + ":" + t.label + ":" + t.store + ":" + std::to_string(t.seed));
    if (s.generating.size() > 1) Mix(&h, std::string(LawName(t.law)));
    for (const auto& [n, v] : t.set) Mix(&h, n + "=" + Exact(v));
  }
  return h;
}

std::string_view StudyDirectionsName(StudyDirections d) {
  switch (d) {
    case StudyDirections::kUp: return "up";
    case StudyDirections::kDown: return "down";
    case StudyDirections::kBoth: return "both";
    default: return "alternate";
  }
}

std::string HashHex(std::uint64_t h) {
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace rubid
