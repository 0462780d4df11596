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
  doc["rubid_version"] = RUBID_VERSION;
  doc["settings"] = {{"config", "fits/rk4.toml"},
                     {"data", {"data/rk4-synthetic.h5"}},
                     {"laws", {"piecewise", "rebound"}},
                     {"free", {"e", "beta", "Kc", "mu", "nu"}},
                     {"features", {"pp_x", "pp_y"}},
                     {"sigma_um", {{"pp_x", sigma_um}, {"pp_y", sigma_um}}},
                     {"loss", "trivial"},
                     {"starts", 8},
                     {"solver", "levenberg-marquardt"}};
  json sweeps = json::array();
  const std::pair<const char*, Out*> named[] = {{"d100_up", &tu}, {"d100_down", &td}};
  for (auto [name, o] : named) {
    json s = {{"name", name}, {"file", "data/rk4-synthetic.h5"},
              {"direction", std::string(name).find("up") != std::string::npos ? "up" : "down"},
              {"synthetic", true}, {"heldout", false}, {"clearance_m", truth.d},
              {"noise_m", 1.0e-6}, {"n_bins", o->rpm.size()},
              {"measured", {{"speed_rpm", o->rpm}, {"pp_x_um", R(o->ppx)}, {"pp_y_um", R(o->ppy)}}}};
    json orbits = json::array();
    for (std::size_t i = 0; i < o->orbit_x.size(); ++i) {
      orbits.push_back({{"speed_rpm", orbit_rpm}, {"x_um", R(o->orbit_x[i])}, {"y_um", R(o->orbit_y[i])}});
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
    auto add = [&](const Out& meas, const Out& fit) {
      for (std::size_t i = 0; i < meas.rpm.size(); ++i) {
        const double rx = (meas.ppx[i] - fit.ppx[i]) / sigma_um, ry = (meas.ppy[i] - fit.ppy[i]) / sigma_um;
        ss += rx * rx + ry * ry;
        n += 2;
      }
    };
    add(tu, fu);
    add(td, fd);
    const bool piecewise = m->law == ContactLaw::kPiecewiseLinear;
    json params;
    auto p = [&](const char* name, double v, double se, const char* unit, bool free, bool ident,
                 const char* reason) {
      json j = {{"value", v}, {"unit", unit}, {"free", free}};
      if (free) {
        j["stderr"] = se;
        j["ci95"] = {v - 1.96 * se, v + 1.96 * se};
        j["identifiable"] = ident;
        if (reason[0]) j["reason"] = reason;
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
    curves.push_back({{"sweep", "d100_up"}, {"speed_rpm", fu.rpm}, {"pp_x_um", R(fu.ppx)}, {"pp_y_um", R(fu.ppy)}});
    curves.push_back({{"sweep", "d100_down"}, {"speed_rpm", fd.rpm}, {"pp_x_um", R(fd.ppx)}, {"pp_y_um", R(fd.ppy)}});
    json orbits = json::array();
    const std::pair<const char*, Out*> fits[] = {{"d100_up", &fu}, {"d100_down", &fd}};
    for (auto [name, o] : fits) {
      for (std::size_t i = 0; i < o->orbit_x.size(); ++i) {
        orbits.push_back({{"sweep", name}, {"speed_rpm", orbit_rpm}, {"x_um", R(o->orbit_x[i])}, {"y_um", R(o->orbit_y[i])}});
      }
    }
    json starts = json::array();
    for (int i = 0; i < 8; ++i) {
      const bool failed = !piecewise && i == 5;
      starts.push_back({{"index", i}, {"status", failed ? "failed" : "converged"},
                        {"cost", failed ? json(nullptr) : json(0.5 * ss * (1 + 0.1 * i))}});
    }
    models.push_back({{"law", piecewise ? "piecewise" : "rebound"},
                      {"parameters", params},
                      {"cost", 0.5 * ss},
                      {"rms", std::sqrt(ss / n)},
                      {"n_residuals", n},
                      {"n_parameters", k},
                      {"converged", true},
                      {"starts", starts},
                      {"curves", curves},
                      {"orbits", orbits}});
  }
  doc["models"] = models;
  std::ofstream(path) << doc.dump(1) << "\n";
  std::cerr << "wrote " << path << "\n";
}
