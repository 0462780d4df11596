// Writes a small result.json in the fit's schema from rubid's own simulator, for the report
// tests: "measured" = the piecewise law (Kc = 2000k, mu = 0.1) plus pk-pk noise; fits of the
// piecewise and rebound laws at nearby parameters. Not part of the build; to regenerate, in build/:
//   g++ -std=c++20 -O2 -DRUBID_VERSION='"0.1.0"' -I../include -I/usr/include/eigen3 \
//     ../tests/data/make_report_fixture.cpp -o /tmp/gen $(sed 's/^.*-o rubid //' CMakeFiles/rubid_cli.dir/link.txt)
//   /tmp/gen ../tests/data/report_result.json
// (a stepped sweep by hand: SteppedSweep drops the first sample of each hold, see the report).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>
#include <nlohmann/json.hpp>

#include "rubid/simulate/sweep.h"

using namespace rubid;
using json = nlohmann::ordered_json;

struct Out {
  std::vector<double> rpm, ppx, ppy;
  std::vector<std::vector<double>> orbit_x, orbit_y;  // per orbit speed
};

Out Run(const Model& m, const std::vector<double>& speeds, double orbit_rpm, Phase* phase) {
  SweepOptions o;
  o.settle_revs = 120;
  o.measure_revs = 12;
  o.samples_per_rev = 64;
  o.keep_records = true;
  // A stepped sweep by hand: hold, reset t to a keyphasor mark, sample (as Settle does).
  std::vector<SweepPoint> pts;
  for (double rpm : speeds) {
    const SpeedProfile profile = SpeedProfile::Constant(rpm);
    phase->t = 0.0;
    std::vector<SampleT<double>>* none = nullptr;
    auto st = Advance(m, profile, o.integrator, phase, o.settle_revs * 60.0 / rpm, {}, none);
    if (!st.ok) throw std::runtime_error(st.message);
    phase->t = 0.0;
    SweepPoint pt;
    st = SampleRevolutions(m, profile, o.integrator, phase, 0, o.measure_revs, o.samples_per_rev, &pt.record);
    if (!st.ok) throw std::runtime_error(st.message);
    pt.features = ExtractFeatures(pt.record, o.features);
    pts.push_back(pt);
  }
  Out out;
  for (const auto& p : pts) {
    out.rpm.push_back(std::round(p.features.speed_rpm));
    out.ppx.push_back(p.features.pp_x * 1e6);
    out.ppy.push_back(p.features.pp_y * 1e6);
    if (std::abs(p.features.speed_rpm - orbit_rpm) < 1) {
      std::vector<double> x, y;
      const int S = p.record.samples_per_rev, n = p.record.revs();
      for (int j = 0; j < S; ++j) {
        x.push_back(p.record.x[(n - 1) * S + j] * 1e6);
        y.push_back(p.record.y[(n - 1) * S + j] * 1e6);
      }
      out.orbit_x.push_back(x);
      out.orbit_y.push_back(y);
    }
  }
  return out;
}

std::pair<Out, Out> UpDown(const Model& m, double orbit_rpm) {
  std::vector<double> up, down;
  for (double r = 1300; r <= 2100; r += 50) up.push_back(r);
  down.assign(up.rbegin(), up.rend());
  Phase phase;
  auto st = Settle(m, up.front(), StartState::kLinear, 200, IntegratorOptions{}, &phase);
  if (!st.ok) throw std::runtime_error(st.message);
  Out u = Run(m, up, orbit_rpm, &phase);
  Out d = Run(m, down, orbit_rpm, &phase);
  return {u, d};
}

constexpr int kOrbitBin = 8;  // 1700 rpm in 1300, 1350, ... (up); the down sweep's bin 8 is 1700 too

double R(double v) { return std::round(v * 1000) / 1000; }  // 1 nm: keeps the file small
std::vector<double> R(std::vector<double> v) {
  for (double& x : v) x = R(x);
  return v;
}

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : "result.json";
  const double sigma_um = 1.5, orbit_rpm = 1700;
  Model truth;  // piecewise, d = 0.1 mm, Kc = 2000k, mu = 0.1, e = 36 um
  Model pw = truth;
  pw.Kc = 2030 * truth.k; pw.mu = 0.099; pw.e = 35.95e-6; pw.beta = 0.005;
  Model rb = truth;
  rb.law = ContactLaw::kRebound; rb.nu = 0.12; rb.mu = 0.1; rb.e = 37.4e-6; rb.beta = -0.05;

  auto [tu, td] = UpDown(truth, orbit_rpm);
  std::mt19937 gen(7);
  std::normal_distribution<double> noise(0.0, sigma_um), orbit_noise(0.0, 0.8);
  for (Out* o : {&tu, &td}) {
    for (double& v : o->ppx) v += noise(gen);
    for (double& v : o->ppy) v += noise(gen);
    for (auto& v : o->orbit_x) for (double& x : v) x += orbit_noise(gen);
    for (auto& v : o->orbit_y) for (double& x : v) x += orbit_noise(gen);
  }
  json doc;
  doc["format"] = "rubid-fit-result";
  doc["format_version"] = 1;
  doc["version"] = RUBID_VERSION;
  doc["rubid_version"] = RUBID_VERSION;
  // The fit's settings object (a subset of what rubid fit writes; docs/result-schema.md).
  json settings;
  settings["config"] = "fits/rk4.toml";
  settings["data"] = {"data/rk4-synthetic.h5"};
  settings["sweeps"] = json::array();
  settings["heldout"] = json::array();
  settings["laws"] = {"piecewise", "rebound"};
  settings["free"] = {"e", "beta", "Kc", "mu", "nu"};
  settings["parameters"] = {
      {"e", {{"value", 36e-6}, {"lower", 5e-6}, {"upper", 2e-4}, {"scale", "log"}, {"unit", "m"}}},
      {"Kc", {{"value", 7e7}, {"lower", 7e5}, {"upper", 1.75e9}, {"scale", "log"}, {"unit", "N/m"}}}};
  settings["features"] = {{"pp_x", {{"weight", 1.0}, {"sigma", sigma_um}, {"floor", 1.0}, {"unit", "um"}}},
                          {"pp_y", {{"weight", 1.0}, {"sigma", sigma_um}, {"floor", 1.0}, {"unit", "um"}}}};
  settings["loss"] = "trivial";
  settings["starts"] = 8;
  settings["solver"] = {{"max_iterations", 50}, {"function_tolerance", 1e-6}};
  doc["settings"] = settings;
  doc["data"] = {{{"file", "data/rk4-synthetic.h5"}, {"sweeps", {"d100_up", "d100_down"}}}};
  json sweeps = json::array();
  const std::pair<const char*, Out*> named[] = {{"d100_up", &tu}, {"d100_down", &td}};
  for (auto [name, o] : named) {
    json s = {{"name", name}, {"file", "data/rk4-synthetic.h5"},
              {"direction", std::string(name).find("up") != std::string::npos ? "up" : "down"},
              {"synthetic", true}, {"heldout", false}, {"clearance_m", truth.d},
              {"noise_m", 1.0e-6}, {"n_bins", o->rpm.size()},
              {"speed_min_rpm", o->rpm.front() < o->rpm.back() ? o->rpm.front() : o->rpm.back()},
              {"speed_max_rpm", o->rpm.front() < o->rpm.back() ? o->rpm.back() : o->rpm.front()},
              {"measured", {{"speed_rpm", o->rpm}, {"pp_x_um", R(o->ppx)}, {"pp_y_um", R(o->ppy)}}}};
    json orbits = json::array();
    for (std::size_t i = 0; i < o->orbit_x.size(); ++i) {
      orbits.push_back({{"sweep", name}, {"bin", kOrbitBin}, {"speed_rpm", orbit_rpm}, {"revolutions", 1},
                        {"x_um", R(o->orbit_x[i])}, {"y_um", R(o->orbit_y[i])}});
    }
    s["orbits"] = orbits;
    sweeps.push_back(s);
  }
  doc["sweeps"] = sweeps;
  json models = json::array();
  for (const Model* m : {&pw, &rb}) {
    auto [fu, fd] = UpDown(*m, orbit_rpm);
    double ss = 0;
    int n = 0;
    json sweep_fits = json::array();
    auto add = [&](const char* name, const Out& meas, const Out& fit) {
      double s2 = 0, sx = 0, sy = 0;
      const std::size_t nb = meas.rpm.size();
      for (std::size_t i = 0; i < nb; ++i) {
        const double dx = meas.ppx[i] - fit.ppx[i], dy = meas.ppy[i] - fit.ppy[i];
        s2 += (dx * dx + dy * dy) / (sigma_um * sigma_um);
        sx += dx * dx;
        sy += dy * dy;
      }
      ss += s2;
      n += 2 * nb;
      sweep_fits.push_back({{"name", name}, {"heldout", false}, {"ok", true}, {"message", ""},
                            {"rms", std::sqrt(s2 / (2 * nb))}, {"n_residuals", 2 * nb},
                            {"feature_rms", {{"pp_x_um", std::sqrt(sx / nb)}, {"pp_y_um", std::sqrt(sy / nb)}}}});
    };
    add("d100_up", tu, fu);
    add("d100_down", td, fd);
    const bool piecewise = m->law == ContactLaw::kPiecewiseLinear;
    json params;
    auto p = [&](const char* name, double v, double se, const char* unit, bool free, bool ident,
                 const char* reason) {
      json j = {{"value", v}, {"stderr", nullptr}, {"ci95", nullptr}, {"unit", unit}, {"free", free},
                {"identifiable", free && ident}, {"reason", free ? reason : "fixed"}};
      if (free && ident) {
        j["stderr"] = se;
        j["ci95"] = {v - 1.96 * se, v + 1.96 * se};
      }
      params[name] = j;
    };
    p("e", m->e, 0.4e-6, "m", true, true, "");
    p("beta", m->beta, 0.02, "rad", true, true, "");
    p("db", 0.0, 0, "m", false, true, "");
    p("d", m->d, 0, "m", false, true, "");
    p("m", m->m, 0, "kg", false, true, "");
    p("c", m->c, 0, "kg/s", false, true, "");
    p("k", m->k, 0, "N/m", false, true, "");
    if (piecewise) {
      p("Kc", m->Kc, 160 * truth.k, "N/m", true, true, "");
      p("mu", m->mu, 0.008, "-", true, true, "");
    } else {
      p("nu", m->nu, 0.4, "-", true, false,
        "pk-pk barely depends on nu: singular value 3e-4 of the largest");
      p("mu", m->mu, 0.02, "-", true, true, "");
    }
    const int k = 4;
    json curves = json::array();
    curves.push_back({{"sweep", "d100_up"}, {"heldout", false}, {"speed_rpm", fu.rpm}, {"pp_x_um", R(fu.ppx)}, {"pp_y_um", R(fu.ppy)}});
    curves.push_back({{"sweep", "d100_down"}, {"heldout", false}, {"speed_rpm", fd.rpm}, {"pp_x_um", R(fd.ppx)}, {"pp_y_um", R(fd.ppy)}});
    json orbits = json::array();
    const std::pair<const char*, Out*> fits[] = {{"d100_up", &fu}, {"d100_down", &fd}};
    for (auto [name, o] : fits) {
      for (std::size_t i = 0; i < o->orbit_x.size(); ++i) {
        orbits.push_back({{"sweep", name}, {"bin", kOrbitBin}, {"speed_rpm", orbit_rpm}, {"revolutions", 1},
                          {"x_um", R(o->orbit_x[i])}, {"y_um", R(o->orbit_y[i])}});
      }
    }
    json starts = json::array();
    for (int i = 0; i < 8; ++i) {
      const bool failed = !piecewise && i == 5;
      const bool slow = i == 6;  // ran out of iterations
      starts.push_back({{"index", i}, {"status", failed ? "failed" : slow ? "not converged" : "converged"},
                        {"converged", !failed && !slow}, {"failed", failed},
                        {"cost", failed ? json(nullptr) : json(0.5 * ss * (1 + 0.1 * i))}});
    }
    json names = piecewise ? json{"e", "beta", "Kc", "mu"} : json{"e", "beta", "nu", "mu"};
    json corr = {{1.0, 0.12, -0.31, 0.05}, {0.12, 1.0, 0.02, -0.4}, {-0.31, 0.02, 1.0, 0.62}, {0.05, -0.4, 0.62, 1.0}};
    models.push_back({{"law", piecewise ? "piecewise" : "rebound"},
                      {"fitted", true},
                      {"message", ""},
                      {"parameters", params},
                      {"cost", 0.5 * ss},
                      {"rms", std::sqrt(ss / n)},
                      {"n_residuals", n},
                      {"heldout_rms", nullptr},
                      {"n_parameters", k},
                      {"converged", true},
                      {"best_start", 0},
                      {"starts", starts},
                      {"correlation", {{"names", names}, {"matrix", corr}}},
                      {"singular_values", piecewise ? json{41.0, 12.5, 3.2, 0.8} : json{38.0, 9.1, 2.2, 0.011}},
                      {"curves", curves},
                      {"orbits", orbits},
                      {"sweeps", sweep_fits}});
  }
  doc["models"] = models;
  std::ofstream(path) << doc.dump(1) << "\n";
  std::cerr << "wrote " << path << "\n";
}
