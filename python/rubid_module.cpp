// The rubid Python module (pybind11): simulate, sweep, import_csv, Store, fit. Arrays come back
// as numpy arrays, tables as dicts of them keyed by the store's column names (unit in the name),
// errors as rubid.Error (a RuntimeError) with the library's message. docs/python.md.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <toml.hpp>
#include <vector>

#include "rubid/fit/config.h"
#include "rubid/fit/output.h"
#include "rubid/fit/run.h"
#include "rubid/features/import.h"
#include "rubid/measurements/store.h"
#include "rubid/features/system1.h"
#include "rubid/model/model.h"
#include "rubid/simulate/sweep.h"
#include "rubid/util/units.h"
#include "rubid/version.h"
#include "rubid/features/feature_table.h"

namespace py = pybind11;

namespace rubid::python {
namespace {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void Check(bool ok, const std::string& why) {
  if (!ok) throw Error(why);
}

py::array_t<double> Array(const std::vector<double>& v) { return py::array_t<double>(v.size(), v.data()); }

// A law and parameters {name: SI number or text with a unit ("0.1mm", "2000k")}.
Model MakeModel(const std::string& law, const py::dict& params) {
  Model m;
  Check(ParseLaw(law, &m.law), "law '" + law + "': use piecewise, rebound, hunt-crossley or kelvin-voigt");
  // k first: "2000k" for Kc is a multiple of the shaft stiffness.
  std::vector<std::pair<std::string, py::handle>> items;
  for (auto [k, v] : params) items.emplace_back(py::str(k), v);
  std::stable_partition(items.begin(), items.end(), [](const auto& p) { return p.first == "k"; });
  for (const auto& [name, value] : items) {
    double* p = FindParameter(m, name);
    Check(p != nullptr, "parameter '" + name + "': not a model parameter (m, c, k, e, beta, db, d, Rs, Kc, "
                        "mu, nu, Kh, hc_alpha, Cc, W, W_angle)");
    std::string why;
    if (py::isinstance<py::str>(value)) {
      Check(ParseParameterValue(name, value.cast<std::string>(), m.k, p, &why), why);
    } else {
      *p = value.cast<double>();
    }
  }
  std::string why;
  Check(m.IsValid(&why), why);
  return m;
}

py::dict FeatureDict(const std::vector<Features>& f) {
  py::dict d;
  for (const ReducedColumn& c : MakeReducedTable(f).columns) d[py::str(c.name)] = Array(c.values);
  return d;
}

SweepOptions Options(int settle_revs, int measure_revs, int samples_per_rev, double rtol) {
  SweepOptions o;
  o.settle_revs = settle_revs;
  o.measure_revs = measure_revs;
  o.samples_per_rev = samples_per_rev;
  o.integrator.rtol = rtol;
  o.keep_records = true;
  std::string why;
  Check(o.IsValid(&why), why);
  return o;
}

// Linear steady state at the first speed, then a stepped sweep (a hold per speed).
std::vector<SweepPoint> Stepped(const Model& m, const std::vector<double>& speeds, const SweepOptions& o,
                                const std::string& start) {
  Check(start == "linear" || start == "rest", "start '" + start + "': use linear or rest");
  Check(!speeds.empty(), "no speed given");
  Phase phase;
  std::vector<SweepPoint> pts;
  SimulationStatus st;
  {
    py::gil_scoped_release release;
    st = Settle(m, speeds.front(), start == "linear" ? StartState::kLinear : StartState::kRest, 0,
                o.integrator, &phase);
    if (st.ok) st = SteppedSweep(m, speeds, o, &phase, &pts);
  }
  Check(st.ok, st.message);
  return pts;
}

py::dict Simulate(double rpm, int revs, int settle_revs, int samples_per_rev, const std::string& law,
                  const py::dict& params, const std::string& start, double rtol) {
  const Model m = MakeModel(law, params);
  const std::vector<SweepPoint> pts = Stepped(m, {rpm}, Options(settle_revs, revs, samples_per_rev, rtol), start);
  const SynchronousRecord& r = pts[0].record;
  py::dict d;
  const py::ssize_t n = r.revs(), S = r.samples_per_rev;
  py::array_t<double> x({n, S}), y({n, S});
  std::copy(r.x.begin(), r.x.end(), x.mutable_data());
  std::copy(r.y.begin(), r.y.end(), y.mutable_data());
  std::vector<double> theta(S), t(r.x.size());
  for (py::ssize_t j = 0; j < S; ++j) theta[j] = 360.0 * j / S;
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = 60.0 / rpm * static_cast<double>(i) / S;
  d["speed_rpm"] = rpm;
  d["x_m"] = x;
  d["y_m"] = y;
  d["theta_deg"] = Array(theta);
  d["t_s"] = Array(t);
  py::dict f = FeatureDict({pts[0].features});
  for (auto [k, v] : f) d[k] = v.cast<py::array_t<double>>().at(0);
  return d;
}

py::dict Sweep_(double from_rpm, double to_rpm, double step_rpm, int settle_revs, int measure_revs,
                int samples_per_rev, const std::string& law, const py::dict& params,
                const std::string& start, double rtol, bool records) {
  Check(from_rpm > 0 && to_rpm > 0 && step_rpm > 0, "from_rpm, to_rpm and step_rpm must be > 0 rpm");
  std::vector<double> speeds;
  const int n = static_cast<int>(std::floor(std::abs(to_rpm - from_rpm) / step_rpm + 1e-9));
  for (int i = 0; i <= n; ++i) speeds.push_back(from_rpm + (to_rpm >= from_rpm ? 1 : -1) * step_rpm * i);
  const Model m = MakeModel(law, params);
  const std::vector<SweepPoint> pts =
      Stepped(m, speeds, Options(settle_revs, measure_revs, samples_per_rev, rtol), start);
  std::vector<Features> f;
  for (const SweepPoint& p : pts) f.push_back(p.features);
  py::dict d = FeatureDict(f);
  if (records) {  // each hold's measured revolutions: speeds x revs x samples, contact frame
    const py::ssize_t n = static_cast<py::ssize_t>(pts.size()), S = samples_per_rev;
    py::array_t<double> x({n, static_cast<py::ssize_t>(measure_revs), S}), y({n, static_cast<py::ssize_t>(measure_revs), S});
    for (std::size_t k = 0; k < pts.size(); ++k) {
      std::copy(pts[k].record.x.begin(), pts[k].record.x.end(), x.mutable_data() + k * measure_revs * S);
      std::copy(pts[k].record.y.begin(), pts[k].record.y.end(), y.mutable_data() + k * measure_revs * S);
    }
    d["x_m"] = x;
    d["y_m"] = y;
  }
  return d;
}

py::dict Info(const SweepInfo& in) {
  py::dict d;
  d["name"] = in.name;
  d["synthetic"] = in.synthetic;
  d["clearance_m"] = in.clearance_m;
  d["direction"] = std::string(DirectionName(in.direction));
  d["probe_angles_deg"] = py::make_tuple(in.probe_angle_x_deg, in.probe_angle_y_deg);
  d["source_file"] = in.source;
  d["rig_m_kg"] = in.rig_m_kg;
  d["rig_c_kg_per_s"] = in.rig_c_kg_per_s;
  d["rig_k_N_per_m"] = in.rig_k_N_per_m;
  d["bin_rpm"] = in.bin_rpm;
  d["samples_per_rev"] = in.samples_per_rev;
  d["slow_roll"] = in.slow_roll;
  d["noise_estimate_m"] = in.noise_estimate_m;
  d["hold_settle_revs"] = in.hold_settle_revs;
  d["findings"] = in.findings;
  py::dict syn;
  for (const NamedValue& nv : in.synthesis) std::visit([&](const auto& v) { syn[py::str(nv.name)] = v; }, nv.value);
  d["synthesis"] = syn;
  return d;
}

// A sweep as Python sees it (read-only views built on access).
struct PySweep {
  Sweep s;
  std::string name() const { return s.info.name; }
  py::dict info() const { return Info(s.info); }
  py::dict reduced() const {
    py::dict d;
    for (const ReducedColumn& c : s.reduced.columns) d[py::str(c.name)] = Array(c.values);
    return d;
  }
  py::object full_spectrum() const {
    if (!s.full_spectrum) return py::none();
    const FullSpectrumTable& t = *s.full_spectrum;
    py::array_t<double> amp({static_cast<py::ssize_t>(t.rows()), static_cast<py::ssize_t>(t.order.size())});
    std::copy(t.amp_pp_um.begin(), t.amp_pp_um.end(), amp.mutable_data());
    py::dict d;
    d["order"] = Array(t.order);
    d["amp_pp_um"] = amp;
    d["n_revs"] = py::array_t<int>(t.n_revs.size(), t.n_revs.data());
    d["window"] = t.window;
    return d;
  }
  py::array_t<double> revolution_start_s() const { return Array(s.revolution_start_s); }
  py::array_t<std::uint8_t> revolution_used() const {
    return py::array_t<std::uint8_t>(s.revolution_used.size(), s.revolution_used.data());
  }
  void write(const std::string& path, bool append) const {
    std::string why;
    Check(append ? AppendSweep(path, s, StoreOptions(), &why) : WriteStore(path, {s}, StoreOptions(), &why), why);
  }
};

struct PyStore {
  std::string path;
  std::vector<PySweep> sweeps;
  explicit PyStore(const std::string& p) : path(p) {
    std::vector<Sweep> all;
    std::string why;
    Check(ReadStore(p, false, &all, &why), why);
    for (Sweep& s : all) sweeps.push_back(PySweep{std::move(s)});
  }
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const PySweep& s : sweeps) n.push_back(s.name());
    return n;
  }
  const PySweep& get(const std::string& name) const {
    for (const PySweep& s : sweeps)
      if (s.name() == name) return s;
    throw py::key_error(path + ": no sweep '" + name + "'");
  }
};

PySweep ImportCsv_(const py::object& files, const std::string& clearance, const std::string& direction,
                   std::pair<double, double> probe_angles, const std::string& name,
                   const std::string& format, const std::string& output, double bin_rpm,
                   int settle_revs, bool keep_raw) {
  std::vector<std::string> paths;
  if (py::isinstance<py::str>(files) || py::isinstance(files, py::module_::import("pathlib").attr("PurePath")))
    paths.push_back(py::str(files));
  else
    for (auto f : files) paths.push_back(py::str(f));
  Check(!paths.empty(), "no file given");
  ImportOptions o;
  std::string why;
  if (!ParseQuantity(clearance, "length", &o.clearance_m, &why)) throw Error("clearance: " + why);
  Check(ParseDirection(direction, &o.direction), "direction '" + direction + "': use up or down");
  o.reduce.probe_angle_x_deg = probe_angles.first;
  o.reduce.probe_angle_y_deg = probe_angles.second;
  o.reduce.bin_rpm = bin_rpm;
  o.hold_settle_revs = settle_revs;
  o.name = name;
  o.keep_raw = keep_raw;
  Check(format == "auto" || format == "rubid" || format == "system1", "format '" + format + "': use auto, rubid or system1");
  std::string not_s1;
  const bool s1 = format == "system1" || (format == "auto" && IsSystem1Csv(paths[0], &not_s1));
  if (format == "system1")
    for (const std::string& p : paths)
      if (!IsSystem1Csv(p, &why)) throw Error("format system1: " + why);
  Check(!s1 || paths.size() == 2, "System 1 waveforms: give two files, the x probe's then the y probe's");
  Check(s1 || paths.size() == 1, "a rubid CSV record holds both probes: give one file");
  PySweep out;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = s1 ? ImportSystem1(paths[0], paths[1], o, &out.s, &why) : ImportCsv(paths[0], o, &out.s, &why);
  }
  Check(ok, why);
  if (!output.empty()) out.write(output, false);
  return out;
}

// A Python value as TOML (dicts as tables, lists as arrays).
toml::value Toml(const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return toml::value(v.cast<bool>());
  if (py::isinstance<py::int_>(v)) return toml::value(v.cast<std::int64_t>());
  if (py::isinstance<py::float_>(v)) return toml::value(v.cast<double>());
  if (py::isinstance<py::str>(v)) return toml::value(v.cast<std::string>());
  if (py::isinstance<py::dict>(v)) {
    toml::table t;
    for (auto [k, x] : v.cast<py::dict>()) t[py::str(k)] = Toml(x);
    return toml::value(t);
  }
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    toml::array a;
    for (auto x : v) a.push_back(Toml(x));
    return toml::value(a);
  }
  throw Error("fit config: a value of type " + std::string(py::str(v.get_type().attr("__name__"))) +
              " has no TOML form (use numbers, strings, lists and dicts)");
}

// config: a dict, TOML text, or a .toml file's path; output: a folder for result.json and fit.h5.
py::object Fit(const py::object& config, const std::string& output) {
  FitConfig c;
  std::string why;
  if (py::isinstance<py::dict>(config)) {
    Check(ParseFitConfig(toml::format(Toml(config)), "(dict)", &c, &why), why);
  } else {
    const std::string s = py::str(config);
    if (s.find('\n') == std::string::npos && s.find('=') == std::string::npos)
      Check(LoadFitConfig(s, &c, &why), why);
    else
      Check(ParseFitConfig(s, "(text)", &c, &why), why);
  }
  FitRun run;
  bool ok;
  {
    py::gil_scoped_release release;
    ok = RunFit(c, nullptr, &run, &why);
  }
  Check(ok, why);
  if (!output.empty()) {
    std::filesystem::create_directories(output);
    Check(WriteResultJson((std::filesystem::path(output) / "result.json").string(), run, &why), why);
    Check(WriteFitH5((std::filesystem::path(output) / "fit.h5").string(), run, &why), why);
  }
  return py::module_::import("json").attr("loads")(ResultJson(run));
}

}  // namespace
}  // namespace rubid::python

PYBIND11_MODULE(rubid, m) {
  using namespace rubid::python;
  namespace r = rubid;
  m.doc() = "rubid: rub identification of a rotor rig (simulate, sweep, import, store, fit)";
  m.attr("__version__") = RUBID_VERSION;
  py::register_exception<Error>(m, "Error", PyExc_RuntimeError);
  const py::dict no_params;
  m.def("simulate", &Simulate, py::arg("speed_rpm"), py::arg("revs") = 16, py::arg("settle_revs") = 100,
        py::arg("samples_per_rev") = 128, py::arg("law") = "piecewise", py::arg("params") = no_params,
        py::arg("start") = "linear", py::arg("rtol") = 1e-9,
        "One speed: settle_revs from the start state, then revs revolutions of samples_per_rev "
        "samples (x_m, y_m: revs x samples_per_rev, contact frame) and their features.");
  m.def("sweep", &Sweep_, py::arg("from_rpm"), py::arg("to_rpm"), py::arg("step_rpm") = 10.0,
        py::arg("settle_revs") = 100, py::arg("measure_revs") = 48, py::arg("samples_per_rev") = 128,
        py::arg("law") = "piecewise", py::arg("params") = no_params, py::arg("start") = "linear",
        py::arg("rtol") = 1e-9, py::arg("records") = false,
        "A stepped sweep (as `rubid sweep`): the store's reduced columns, one entry per speed; "
        "records: also x_m, y_m (speeds x measure_revs x samples_per_rev, contact frame).");
  m.def("import_csv", &ImportCsv_, py::arg("files"), py::arg("clearance"), py::arg("direction") = "up",
        py::arg("probe_angles") = std::pair<double, double>{0.0, 90.0}, py::arg("name") = "",
        py::arg("format") = "auto", py::arg("output") = "", py::arg("bin_rpm") = 10.0,
        py::arg("settle_revs") = 100, py::arg("keep_raw") = true,
        "As `rubid import`: a rubid CSV record, or [x.csv, y.csv] System 1 exports; output: a store to write.");
  py::class_<PySweep>(m, "Sweep")
      .def_property_readonly("name", &PySweep::name)
      .def_property_readonly("info", &PySweep::info)
      .def_property_readonly("reduced", &PySweep::reduced)
      .def_property_readonly("full_spectrum", &PySweep::full_spectrum)
      .def_property_readonly("revolution_start_s", &PySweep::revolution_start_s)
      .def_property_readonly("revolution_used", &PySweep::revolution_used)
      .def("write", &PySweep::write, py::arg("path"), py::arg("append") = false)
      .def("__repr__", [](const PySweep& s) {
        return "<rubid.Sweep '" + s.name() + "', " + std::to_string(s.s.reduced.rows()) + " bins>";
      });
  py::class_<PyStore>(m, "Store")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def_readonly("path", &PyStore::path)
      .def_readonly("sweeps", &PyStore::sweeps)
      .def_property_readonly("names", &PyStore::names)
      .def("__getitem__", &PyStore::get, py::return_value_policy::reference_internal)
      .def("__len__", [](const PyStore& s) { return s.sweeps.size(); })
      .def("__repr__", [](const PyStore& s) {
        return "<rubid.Store " + s.path + ", " + std::to_string(s.sweeps.size()) + " sweeps>";
      });
  m.def("fit", &Fit, py::arg("config"), py::arg("output") = "",
        "As `rubid fit`: config a dict or TOML text (over the defaults) or a .toml path; the "
        "result.json contents as a dict; output: a folder to write result.json and fit.h5 to.");
  m.def("linear_pp_m", [](const std::string& law, const py::dict& params, double rpm) {
        return r::LinearSteadyPkPk(MakeModel(law, params), r::RpmToRadPerSec(rpm));
      }, py::arg("law") = "piecewise", py::arg("params") = no_params, py::arg("speed_rpm") = 1000.0,
      "pk-pk of the linear (no contact) steady state, m.");
}
