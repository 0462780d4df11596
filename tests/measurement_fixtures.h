// Shared by the measurement tests: a temporary folder, and a synthetic raw record whose answer
// is known (sinusoids at known amplitude and phase lag, a noisy keyphasor notch of known width).
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "rubid/measurements/raw_record.h"

namespace rubid::testing {

constexpr double kTwoPi = 6.283185307179586;

class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("rubid-meas-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }
  std::vector<std::string> List() const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(path_))
      names.push_back(e.path().filename().string());
    return names;
  }

 private:
  std::filesystem::path path_;
};

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// What the synthetic record holds: speed rpm0 + rate * t (or piecewise linear through knots),
// x = ax(rpm) cos(theta - phx(rpm)) + a2 cos(2 theta - ph2), y = ay cos(theta - phy), in the
// contact frame, seen by probes at the given angles; keyphasor: 0 V baseline, -pulse_V notch of
// width pulse_frac of a revolution whose leading edge (half level) is at theta = 2 pi n, with
// linear edges edge_frac wide.
struct SyntheticSpec {
  double rpm0 = 1500.0, rate_rpm_per_s = 0.0, duration_s = 2.0;
  std::vector<std::pair<double, double>> knots;  // (t s, rpm); when set, overrides the ramp
  double sample_rate_hz = 5000.0;
  std::function<double(double rpm)> ax = [](double) { return 50e-6; };  // m (single amplitude)
  std::function<double(double rpm)> phx = [](double) { return 0.7; };   // rad, phase lag
  double ay = 30e-6, phy = 2.0;
  double a2 = 5e-6, ph2 = 1.0;   // 2X in x
  double mean_x = 3e-6, mean_y = -2e-6;
  double probe_x_deg = 0.0, probe_y_deg = 90.0;
  double noise_m = 0.0;
  double pulse_V = 10.0, pulse_frac = 0.05, edge_frac = 0.004, kp_noise_V = 0.2;
  unsigned seed = 1;
};

inline std::vector<std::pair<double, double>> Knots(const SyntheticSpec& s) {
  if (!s.knots.empty()) return s.knots;
  return {{0.0, s.rpm0}, {s.duration_s, s.rpm0 + s.rate_rpm_per_s * s.duration_s}};
}

inline double Rpm(const SyntheticSpec& s, double t) {
  const auto k = Knots(s);
  for (std::size_t i = 1; i < k.size(); ++i)
    if (t <= k[i].first || i + 1 == k.size())
      return k[i - 1].second + (k[i].second - k[i - 1].second) * (t - k[i - 1].first) /
                                   (k[i].first - k[i - 1].first);
  return k.back().second;
}

// Shaft angle, rad: the exact integral of the piecewise-linear speed, starting half a revolution
// before a mark, so that the first event is well inside the record.
inline double Theta(const SyntheticSpec& s, double t) {
  const auto k = Knots(s);
  double rev = -0.5;
  for (std::size_t i = 1; i < k.size(); ++i) {
    const double a = k[i - 1].first, b = (i + 1 == k.size()) ? std::max(t, k[i].first) : k[i].first;
    const double end = std::min(t, b);
    if (end <= a) break;
    rev += 0.5 * (Rpm(s, a) + Rpm(s, end)) * (end - a) / 60.0;
  }
  return kTwoPi * rev;
}

inline RawRecord MakeSynthetic(const SyntheticSpec& s) {
  RawRecord r;
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const auto n = static_cast<std::size_t>(Knots(s).back().first * s.sample_rate_hz);
  const double cx = std::cos(s.probe_x_deg * kTwoPi / 360), sx = std::sin(s.probe_x_deg * kTwoPi / 360);
  const double cy = std::cos(s.probe_y_deg * kTwoPi / 360), sy = std::sin(s.probe_y_deg * kTwoPi / 360);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = i / s.sample_rate_hz;
    const double th = Theta(s, t);
    const double rpm = Rpm(s, t);
    const double X = s.mean_x + s.ax(rpm) * std::cos(th - s.phx(rpm)) + s.a2 * std::cos(2 * th - s.ph2);
    const double Y = s.mean_y + s.ay * std::cos(th - s.phy);
    r.time_s.push_back(t);
    r.x_m.push_back(static_cast<float>(X * cx + Y * sx + s.noise_m * noise(rng)));
    r.y_m.push_back(static_cast<float>(X * cy + Y * sy + s.noise_m * noise(rng)));
    double f = th / kTwoPi - std::floor(th / kTwoPi);  // fraction of the revolution
    if (f > 0.5) f -= 1.0;
    const double e = s.edge_frac;
    double level = 0.0;  // 0 .. 1 of the notch depth
    if (f > -e / 2 && f < e / 2) level = (f + e / 2) / e;
    else if (f >= e / 2 && f <= s.pulse_frac - e / 2) level = 1.0;
    else if (f > s.pulse_frac - e / 2 && f < s.pulse_frac + e / 2) level = (s.pulse_frac + e / 2 - f) / e;
    r.keyphasor_V.push_back(static_cast<float>(-s.pulse_V * level + s.kp_noise_V * noise(rng)));
  }
  return r;
}

// The keyphasor events of the spec: times where theta = 2 pi n, within the record.
inline std::vector<double> TrueEdges(const SyntheticSpec& s) {
  std::vector<double> e;
  const double end = Knots(s).back().first - 1.0 / s.sample_rate_hz;
  for (int k = 0; Theta(s, end) > kTwoPi * k; ++k) {
    double lo = 0.0, hi = end;
    for (int it = 0; it < 100; ++it) {
      const double mid = 0.5 * (lo + hi);
      (Theta(s, mid) < kTwoPi * k ? lo : hi) = mid;
    }
    e.push_back(0.5 * (lo + hi));
  }
  return e;
}

// The record as CSV with x, y in um.
inline void WriteCsv(const RawRecord& r, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fprintf(f, "time_s,x_um,y_um,keyphasor_V\n");
  for (std::size_t i = 0; i < r.size(); ++i)
    std::fprintf(f, "%.9g,%.6g,%.6g,%.5g\n", r.time_s[i], r.x_m[i] * 1e6, r.y_m[i] * 1e6,
                 r.keyphasor_V[i]);
  std::fclose(f);
}

}  // namespace rubid::testing
