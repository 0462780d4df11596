#include "rubid/simulate/extrema.h"

#include <algorithm>
#include <cmath>

#include "rubid/simulate/dopri5.h"
#include "rubid/simulate/linear_flow.h"
#include "rubid/simulate/taylor_flow.h"

namespace rubid {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A point of the step's dense output: (x, x', y, y') tau into the step, and (x'', y'') where the
// dense output gives them (the closed form), else NaN.
struct Point {
  double tau, x, vx, y, vy;
  double ax = NAN, ay = NAN;
};

// The zero of the rate v (x' or y') between two points where it changes sign; returns the
// position there. Newton where the dense output gives the rate's slope (quadratic: two or three
// evaluations), else the Illinois variant of regula falsi; either kept inside the bracket, which
// every evaluation shrinks. The position is stationary at the zero: a time error dt moves it by
// ~ x'' dt^2 / 2, so a bracket of 1e-10 of the piece leaves the extreme exact to rounding.
template <typename At>
double StationaryValue(const Point& a, const Point& b, bool is_x, At&& at) {
  auto rate = [&](const Point& p) { return is_x ? p.vx : p.vy; };
  auto slope = [&](const Point& p) { return is_x ? p.ax : p.ay; };
  Point lo = a, hi = b;
  double flo = rate(lo), fhi = rate(hi);
  int side = 0;
  const double tol = 1e-10 * (b.tau - a.tau);
  Point m = std::abs(flo) < std::abs(fhi) ? lo : hi;
  double tau = m.tau - rate(m) / slope(m);
  for (int it = 0; it < 100 && hi.tau - lo.tau > tol; ++it) {
    if (!(tau > lo.tau && tau < hi.tau)) tau = (lo.tau * fhi - hi.tau * flo) / (fhi - flo);
    if (!(tau > lo.tau && tau < hi.tau)) tau = 0.5 * (lo.tau + hi.tau);
    m = at(tau);
    const double fm = rate(m);
    if (fm == 0) break;
    tau = m.tau - fm / slope(m);  // NaN without a slope
    if (std::abs(tau - m.tau) <= tol && tau > lo.tau && tau < hi.tau) {
      m = at(tau);
      break;
    }
    if ((fm > 0) == (flo > 0)) {
      lo = m;
      flo = fm;
      if (side == -1) fhi *= 0.5;
      side = -1;
    } else {
      hi = m;
      fhi = fm;
      if (side == 1) flo *= 0.5;
      side = 1;
    }
  }
  return is_x ? m.x : m.y;
}

void Take(double v, double* lo, double* hi) {
  *lo = std::min(*lo, v);
  *hi = std::max(*hi, v);
}

// Scans the step in `pieces` equal parts (each short enough to hold at most one zero of x' and of
// y'), taking every point's positions and each sign change's stationary value.
template <typename At>
void ScanStep(double h, int pieces, At&& at, Extrema* e) {
  Point a = at(0.0);
  Take(a.x, &e->min_x, &e->max_x);
  Take(a.y, &e->min_y, &e->max_y);
  for (int i = 1; i <= pieces; ++i) {
    const Point b = at(i == pieces ? h : h * i / pieces);
    Take(b.x, &e->min_x, &e->max_x);
    Take(b.y, &e->min_y, &e->max_y);
    if ((a.vx > 0 && b.vx < 0) || (a.vx < 0 && b.vx > 0)) {
      Take(StationaryValue(a, b, true, at), &e->min_x, &e->max_x);
    }
    if ((a.vy > 0 && b.vy < 0) || (a.vy < 0 && b.vy > 0)) {
      Take(StationaryValue(a, b, false, at), &e->min_y, &e->max_y);
    }
    a = b;
  }
}

}  // namespace

void Extrema::AddStep(double h, double omega, const State& sa, const State& fa, const State& sb,
                      const State& fb, const LinearFlow* exact,
                      const TaylorFlow<double>* series) {
  ++steps;
  if (!(h > 0)) {
    Take(sa.x, &min_x, &max_x);
    Take(sa.y, &min_y, &max_y);
    return;
  }
  if (exact) {
    // Pieces of at most 1/8 revolution and a quarter of the mode's fastest period (twice the
    // closed form's event step, 1/8 of it): zeros of a rate lie half a period apart.
    double piece = 2 * exact->max_step();
    if (omega > 0) piece = std::min(piece, 2 * kPi / omega / 8);
    const int pieces = static_cast<int>(std::min(1e6, std::max(1.0, std::ceil(h / piece))));
    ScanStep(h, pieces, [&](double tau) {
      State rate;
      const State z = exact->AtWithRate(tau, &rate);
      return Point{tau, z.x, z.vx, z.y, z.vy, rate.vx, rate.vy};
    }, this);
    return;
  }
  if (series) {
    // A Taylor step (up to 1/8 revolution): its series and the series' rate, in pieces of at
    // most 1/32 revolution (zeros of x' and y' lie further apart outside contact; a contact
    // step is shorter than its period).
    double piece = h / 4;
    if (omega > 0) piece = std::min(piece, 2 * kPi / omega / 32);
    const int pieces = static_cast<int>(std::min(1e6, std::max(1.0, std::ceil(h / piece))));
    ScanStep(h, pieces, [&](double tau) {
      State rate;
      const State z = tau == h ? sb : series->At(tau, &rate);
      if (tau == h) rate = fb;  // the end exactly, as the integrator took it
      return Point{tau, z.x, z.vx, z.y, z.vy, rate.vx, rate.vy};
    }, this);
    return;
  }
  // A numerical step (at most 1/16 revolution): the quintic Hermite of its ends, checked at
  // quarters so that a zero pair inside (a small wiggle) is not missed.
  ScanStep(h, 4, [&](double tau) {
    Point p{tau, 0, 0, 0, 0};
    const double u = tau / h;
    QuinticHermite(sa.x, sa.vx, fa.vx, sb.x, sb.vx, fb.vx, h, u, &p.x, &p.vx);
    QuinticHermite(sa.y, sa.vy, fa.vy, sb.y, sb.vy, fb.vy, h, u, &p.y, &p.vy);
    if (tau == h) {  // the end exactly, not its interpolation's rounding
      p = {tau, sb.x, sb.vx, sb.y, sb.vy};
    }
    return p;
  }, this);
}

}  // namespace rubid
