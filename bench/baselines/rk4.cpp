// Fixed-step classical RK4, the paper's kind of integrator: a constant step of 1/2000 revolution
// and a force that tests y > d, |r| > db and the slip sign at every stage.
#include <cmath>
#include <string>

#include "baseline.h"
#include "rotor.h"

namespace rubid::bench {
namespace {

class Rk4 : public Baseline {
 public:
  explicit Rk4(int steps_per_rev) : n_(steps_per_rev) {}
  std::string name() const override { return "rk4"; }

  HoldStatus Hold(const Model& model, double rpm, int settle, int measure, int spr, double u[4],
                  SynchronousRecord* record, HoldStats* stats) override {
    const Rotor r(model, rpm);
    const double period = 60.0 / rpm;
    const double h = period / n_;
    const long steps = static_cast<long>(settle + measure) * n_;
    const long total = static_cast<long>(measure) * spr;
    record->samples_per_rev = spr;
    record->x.assign(total, 0.0);
    record->y.assign(total, 0.0);
    record->rpm.assign(measure, rpm);
    auto sample_time = [&](long i) { return (static_cast<double>(settle) * spr + i) * period / spr; };
    auto f = [&](double t, const double* y, double* dy) { r.Rhs(r.SideOf(y), t, y, dy); };

    double k1[4], k2[4], k3[4], k4[4], tmp[4], u1[4];
    f(0.0, u, k1);
    long next = 0;
    for (long i = 0; i < steps; ++i) {
      const double t0 = i * h, t1 = (i + 1) * h;
      for (int c = 0; c < 4; ++c) tmp[c] = u[c] + 0.5 * h * k1[c];
      f(t0 + 0.5 * h, tmp, k2);
      for (int c = 0; c < 4; ++c) tmp[c] = u[c] + 0.5 * h * k2[c];
      f(t0 + 0.5 * h, tmp, k3);
      for (int c = 0; c < 4; ++c) tmp[c] = u[c] + h * k3[c];
      f(t1, tmp, k4);
      for (int c = 0; c < 4; ++c) u1[c] = u[c] + h / 6.0 * (k1[c] + 2 * k2[c] + 2 * k3[c] + k4[c]);
      for (; next < total && sample_time(next) <= t1 + 1e-9 * h; ++next) {
        const double w = (sample_time(next) - t0) / h;
        record->x[next] = CubicHermite(u[0], u[2], u1[0], u1[2], h, w);
        record->y[next] = CubicHermite(u[1], u[3], u1[1], u1[3], h, w);
      }
      for (int c = 0; c < 4; ++c) u[c] = u1[c];
      f(t1, u, k1);  // the next step's first stage
    }
    stats->steps += steps;
    stats->rhs += 4 * steps + 1;
    if (!(std::isfinite(u[0]) && std::isfinite(u[1]))) {
      return {false, "rk4: non-finite state at " + std::to_string(rpm) + " rpm"};
    }
    return {};
  }

 private:
  int n_;
};

}  // namespace

std::unique_ptr<Baseline> MakeRk4(int steps_per_rev) { return std::make_unique<Rk4>(steps_per_rev); }

HoldStatus BaselineSweep(Baseline& baseline, const Model& model,
                         const std::vector<double>& speeds_rpm, int settle, int measure, int spr,
                         const FeatureOptions& features, double u[4], std::vector<Features>* out,
                         HoldStats* stats) {
  SynchronousRecord record;
  for (double rpm : speeds_rpm) {
    HoldStatus st = baseline.Hold(model, rpm, settle, measure, spr, u, &record, stats);
    if (!st.ok) return st;
    out->push_back(ExtractFeatures(record, features));
  }
  return {};
}

}  // namespace rubid::bench
