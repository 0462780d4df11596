#include "rubid/bifurcation/continuation.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>

#include "rubid/simulate/sweep.h"
#include "rubid/util/units.h"

namespace rubid {
namespace {

using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat45 = Eigen::Matrix<double, 4, 5>;
using Mat5 = Eigen::Matrix<double, 5, 5>;

// A speed in a message: "1648.3 rpm".
std::string Rpm(double rpm) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f rpm", rpm);
  return buf;
}

// The continuation's coordinates u = (x, y, x'/w0, y'/w0 in um; v), v the speed in rpm or, in a
// parameter continuation at a fixed speed, the parameter in units of `scale` (SI).
struct Frame {
  const Model& model;
  const ContinuationOptions& o;
  PeriodicOrbitOptions orbit;  // with the branch's period
  double w0;                   // rad/s
  std::string param;           // "": v is the speed; else the parameter continued
  double rpm = 0.0;            // parameter continuation: the fixed speed
  double scale = 1.0;          // parameter continuation: SI units per unit of v
  Model ModelAt(double v) const {
    Model m = model;
    if (!param.empty()) *FindParameter(m, param) = v * scale;
    return m;
  }
  double RpmAt(double v) const { return param.empty() ? v : rpm; }
  double Value(double v) const { return param.empty() ? 0.0 : v * scale; }  // BranchPoint::parameter
  std::string Where(double v) const {
    if (param.empty()) return Rpm(v);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s = %.6g", param.c_str(), v * scale);
    return buf;
  }
  Eigen::Vector4d S() const { return {1e6, 1e6, 1e6 / w0, 1e6 / w0}; }
  State ToState(const Vec5& u) const {
    return {u[0] * 1e-6, u[1] * 1e-6, u[2] * 1e-6 * w0, u[3] * 1e-6 * w0};
  }
  Vec5 ToU(const State& s, double rpm) const {
    Vec5 u;
    u << s.x * 1e6, s.y * 1e6, s.vx * 1e6 / w0, s.vy * 1e6 / w0, rpm;
    return u;
  }
};

// A solved point of the extended system: on the branch, with its Jacobian and tangent.
struct Point {
  Vec5 u = Vec5::Zero();
  Vec5 tangent = Vec5::Zero();
  Mat45 A = Mat45::Zero();  // [S (M - I) S^-1, S dP/d(rpm)]
  PeriodicOrbit orbit;
  int iterations = 0;
};

Eigen::Vector4d Vec(const State& s) { return {s.x, s.y, s.vx, s.vy}; }

// G(u) = S (P^n(x) - x) and its Jacobian; dP/d(rpm) by a central difference in speed.
bool Evaluate(const Frame& f, const Vec5& u, Eigen::Vector4d* G, Point* p, std::string* why) {
  const State x = f.ToState(u);
  const double rpm = f.RpmAt(u[4]);
  const double h = f.o.speed_difference_rpm;  // in units of v
  const Model model = f.ModelAt(u[4]);
  if (!(f.RpmAt(u[4] - h) > 0) || !f.ModelAt(u[4] - h).IsValid(why) || !model.IsValid(why) ||
      !f.ModelAt(u[4] + h).IsValid(why)) {
    *why = "the branch left the model's range at " + f.Where(u[4]) + ": " + *why;
    return false;
  }
  const ReturnMap m = EvaluateReturnMap(model, rpm, x, f.orbit, true);
  const ReturnMap up =
      m.ok ? EvaluateReturnMap(f.ModelAt(u[4] + h), f.RpmAt(u[4] + h), x, f.orbit, false) : m;
  const ReturnMap dn =
      up.ok ? EvaluateReturnMap(f.ModelAt(u[4] - h), f.RpmAt(u[4] - h), x, f.orbit, false) : up;
  if (!dn.ok) {
    *why = dn.message;
    return false;
  }
  const Eigen::Vector4d S = f.S();
  *G = S.cwiseProduct(Vec(m.image) - Vec(x));
  p->A.leftCols<4>() = S.asDiagonal() * (m.monodromy - Eigen::Matrix4d::Identity()) *
                       S.cwiseInverse().asDiagonal();
  p->A.col(4) = S.cwiseProduct(Vec(up.image) - Vec(dn.image)) / (2 * h);
  p->u = u;
  p->orbit.speed_rpm = rpm;
  p->orbit.period_revs = f.orbit.period_revs;
  p->orbit.state = x;
  p->orbit.monodromy = m.monodromy;
  p->orbit.contacts_per_period = m.contacts;
  p->orbit.residual_m = (Vec(m.image) - Vec(x)).cwiseProduct(Eigen::Vector4d(1, 1, 1 / f.w0, 1 / f.w0))
                            .cwiseAbs().maxCoeff();
  return G->allFinite() && p->A.allFinite();
}

// The unit null vector of A, on the side of prev.
Vec5 Tangent(const Mat45& A, const Vec5& prev) {
  Mat5 J;
  J.topRows<4>() = A;
  J.row(4) = prev.transpose();
  Vec5 rhs = Vec5::Zero();
  rhs[4] = 1;
  const Vec5 t = J.fullPivLu().solve(rhs);
  return t / t.norm();
}

double RadiusUm(const Vec5& u) {
  return std::max({std::hypot(u[0], u[2]), std::hypot(u[1], u[3]), 1.0});
}

// Newton on [G(u); t.(u - pred)] = 0 from the prediction: the point on the branch in the
// hyperplane through pred normal to t (Keller's pseudo-arclength condition).
// other_contacts (if given): set when an iterate has another contact count than `contacts`.
bool Correct(const Frame& f, const Vec5& pred, const Vec5& t, Point* out, std::string* why,
             int contacts = -1, bool* other_contacts = nullptr) {
  Vec5 u = pred;
  for (int it = 0; it <= f.o.max_corrector_iterations; ++it) {
    Eigen::Vector4d G;
    Point p;
    if (!Evaluate(f, u, &G, &p, why)) return false;
    if (other_contacts && p.orbit.contacts_per_period != contacts) *other_contacts = true;
    const double tol = f.orbit.newton_tolerance * RadiusUm(u);
    if (G.cwiseAbs().maxCoeff() <= tol && it > 0) {
      p.tangent = Tangent(p.A, t);
      p.iterations = it;
      p.orbit.converged = true;
      p.orbit.iterations = it;
      SetFloquet(f.orbit, &p.orbit);
      *out = p;
      return p.tangent.allFinite();
    }
    Mat5 J;
    J.topRows<4>() = p.A;
    J.row(4) = t.transpose();
    Vec5 H;
    H.head<4>() = G;
    H[4] = t.dot(u - pred);
    const Vec5 du = J.fullPivLu().solve(-H);
    if (!du.allFinite()) {
      *why = "singular corrector at " + f.Where(u[4]);
      return false;
    }
    u += du;
  }
  *why = "the corrector did not converge near " + f.Where(pred[4]);
  return false;
}

// Test functions whose zeros are the bifurcations (Kuznetsov, ch. 10): the tangent's speed
// component (fold), det(M + I) (period doubling) and the bialternate product
// prod_{i<j} (mu_i mu_j - 1) (Neimark-Sacker: a pair with mu_i mu_j = 1).
double FoldTest(const Point& p) { return p.tangent[4]; }
double PeriodDoublingTest(const Point& p) {
  return (p.orbit.monodromy + Eigen::Matrix4d::Identity()).determinant();
}
double NeimarkSackerTest(const Point& p) {
  std::complex<double> prod = 1.0;
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) prod *= p.orbit.multipliers[i] * p.orbit.multipliers[j] - 1.0;
  }
  return prod.real();
}

struct Crossing {
  BifurcationKind kind;
  double sigma;
  Point point;
  Point before, after;  // the final bracket's ends, either side of the zero (or the jump)
};

// Multipliers outside the unit circle (beyond the stability tolerance): a real one through +1
// or -1 changes the count by 1, a complex pair through the circle by 2.
int Outside(const PeriodicOrbitOptions& o, const PeriodicOrbit& orb) {
  int n = 0;
  for (const auto& mu : orb.multipliers) n += std::abs(mu) > 1.0 + o.stability_tolerance;
  return n;
}

// Whether a real multiplier crossed the unit circle between two points: the count outside
// changed by an odd number (a fold or a period doubling; a complex pair changes it by 2).
bool OddCountChange(const Frame& f, const Point& a, const Point& b) {
  return (Outside(f.orbit, a.orbit) - Outside(f.orbit, b.orbit)) % 2 != 0;
}

// The zero of a test function between prev (sigma = 0) and next (sigma = ds along prev's
// tangent): regula falsi (Illinois) for a continuous g, bisection for a discrete one, until the
// bracket is shorter than locate_rpm / 2 (|t| = 1: the speed moves less than that over it).
bool Locate(const Frame& f, const Point& prev, const Point& next, double ds, double g0, double g1,
            const std::function<double(const Point&)>& g, bool discrete, Crossing* out) {
  double a = 0, b = ds, ga = g0, gb = g1;
  Point pa = prev, pb = next;
  int side = 0;
  for (int it = 0; it < 60 && b - a > 0.5 * f.o.locate_rpm; ++it) {
    double s = discrete ? 0.5 * (a + b) : b - gb * (b - a) / (gb - ga);
    s = std::clamp(s, a + 0.02 * (b - a), b - 0.02 * (b - a));
    Point p;
    std::string why;
    if (!Correct(f, prev.u + s * prev.tangent, prev.tangent, &p, &why)) return false;
    const double gs = g(p);
    if ((gs > 0) == (ga > 0)) {
      a = s;
      ga = gs;
      pa = p;
      if (side == -1) gb *= 0.5;
      side = -1;
    } else {
      b = s;
      gb = gs;
      pb = p;
      if (side == 1) ga *= 0.5;
      side = 1;
    }
  }
  out->sigma = 0.5 * (a + b);
  out->before = pa;
  out->after = pb;
  std::string why;
  return Correct(f, prev.u + out->sigma * prev.tangent, prev.tangent, &out->point, &why);
}

// The distance from the unit circle of the complex multiplier nearest it (0 < arg < pi: a
// pair, not a real multiplier); infinity when there is none.
double ComplexPairOffCircle(const PeriodicOrbit& orb) {
  double best = HUGE_VAL;
  for (const auto& mu : orb.multipliers) {
    const double arg = std::abs(std::arg(mu));
    if (arg > 1e-3 && arg < kPi - 1e-3) best = std::min(best, std::abs(std::abs(mu) - 1));
  }
  return best;
}

// Whether a located zero of the bialternate product is a Neimark-Sacker point: a complex pair
// crosses the unit circle (the count outside changes by 2 over the step) and is on it at the
// located point and at both ends of the final bracket (a product that jumps sign at a corner of
// the map, a contact or a dead-band edge, leaves the pair off the circle there), with no contact
// beginning or ending inside that bracket. A real pair mu, 1/mu (a neutral saddle) also zeroes
// the product and is no Neimark-Sacker.
bool IsNeimarkSacker(const PeriodicOrbitOptions& o, const Point& prev, const Point& next,
                     const Crossing& c) {
  constexpr double kOnCircle = 1e-2;
  return std::abs(Outside(o, prev.orbit) - Outside(o, next.orbit)) == 2 &&
         c.before.orbit.contacts_per_period == c.after.orbit.contacts_per_period &&
         ComplexPairOffCircle(c.point.orbit) < kOnCircle &&
         ComplexPairOffCircle(c.before.orbit) < kOnCircle &&
         ComplexPairOffCircle(c.after.orbit) < kOnCircle;
}

// Every bifurcation between two consecutive points, located, by increasing arclength. A fold
// (a real multiplier through +1 at a turning point) and a period doubling (through -1) change
// the count of multipliers outside the unit circle by an odd number over the step, a
// Neimark-Sacker by 2 (IsNeimarkSacker); a test-function zero without it is no bifurcation.
std::vector<Crossing> FindCrossings(const Frame& f, const Point& prev, const Point& next,
                                    double ds) {
  std::vector<Crossing> found;
  const bool odd_change = OddCountChange(f, prev, next);
  auto test = [&](BifurcationKind kind, const std::function<double(const Point&)>& g,
                  bool discrete) {
    const double g0 = g(prev), g1 = g(next);
    if ((g0 > 0) == (g1 > 0)) return;
    Crossing c{kind, 0.0, {}, {}, {}};
    if (Locate(f, prev, next, ds, g0, g1, g, discrete, &c)) found.push_back(c);
  };
  test(BifurcationKind::kFold, FoldTest, false);  // its count is checked by AddCrossings
  if (odd_change) test(BifurcationKind::kPeriodDoubling, PeriodDoublingTest, false);
  test(BifurcationKind::kNeimarkSacker, NeimarkSackerTest, false);
  if (f.o.detect_grazing && prev.orbit.contacts_per_period != next.orbit.contacts_per_period) {
    const int c0 = prev.orbit.contacts_per_period;
    test(BifurcationKind::kGrazing,
         [c0](const Point& p) { return p.orbit.contacts_per_period == c0 ? -1.0 : 1.0; }, true);
  }
  found.erase(std::remove_if(found.begin(), found.end(), [&](const Crossing& c) {
                return c.kind == BifurcationKind::kNeimarkSacker && !IsNeimarkSacker(f.orbit, prev, next, c);
              }), found.end());
  std::sort(found.begin(), found.end(),
            [](const Crossing& a, const Crossing& b) { return a.sigma < b.sigma; });
  return found;
}

BranchPoint ToBranchPoint(const Frame& f, const Point& p, BifurcationKind kind) {
  BranchPoint b;
  b.orbit = p.orbit;
  b.parameter = f.Value(p.u[4]);
  b.speed_tangent = p.tangent[4];
  b.bifurcation = kind;
  return b;
}

// Whether a new point is back on the branch's earlier part (not its last few points): the
// branch closed on itself (an isola) or a corner sent it back along itself.
bool Revisits(const std::vector<Vec5>& visited, const Vec5& u, double ds) {
  for (size_t k = 0; k + 5 < visited.size(); ++k) {
    if ((visited[k] - u).norm() < 0.5 * ds) return true;
  }
  return false;
}

// The first point: the start orbit with its Jacobian and its tangent toward `direction`.
bool StartPoint(const Frame& f, const PeriodicOrbit& start, double v, int direction, Point* p,
                std::string* why) {
  Eigen::Vector4d G;
  const Vec5 u = f.ToU(start.state, v);
  if (!Evaluate(f, u, &G, p, why)) return false;
  Vec5 e = Vec5::Zero();
  e[4] = direction;
  p->tangent = Tangent(p->A, e);
  p->orbit = start;
  return p->tangent.allFinite();
}

// The branch's end on a boundary of the speed range: the orbit at exactly that speed, from the
// state interpolated between the points either side.
bool ClipToBoundary(const Frame& f, const Point& in, const Point& out, double boundary, Point* p) {
  const double s = (boundary - in.u[4]) / (out.u[4] - in.u[4]);
  const Vec5 guess = in.u + s * (out.u - in.u);
  const PeriodicOrbit orb =
      FindPeriodicOrbit(f.ModelAt(boundary), f.RpmAt(boundary), f.ToState(guess), f.orbit);
  if (!orb.converged) return false;
  std::string why;
  if (!StartPoint(f, orb, boundary, in.tangent[4] > 0 ? 1 : -1, p, &why)) return false;
  p->tangent = Tangent(p->A, in.tangent);
  return true;
}

// One sampled period of each point: its 1X (features.h) and its true pk-pk (the trajectory's
// extremes between the samples), as a stepped sweep gives them.
void AddFeatures(const Frame& f, Branch* b) {
  const ContinuationOptions& o = f.o;
  for (BranchPoint& p : b->points) {
    const Model model = f.param.empty() ? f.model : f.ModelAt(p.parameter / f.scale);
    const SpeedProfile hold = SpeedProfile::Constant(p.orbit.speed_rpm);
    Phase ph;
    ph.s = p.orbit.state;
    ph.mode = ConsistentMode(model, hold, 0.0, ph.s);
    SynchronousRecord rec;
    Extrema peaks;
    if (SampleRevolutions(model, hold, o.orbit.integrator, &ph, 0, p.orbit.period_revs,
                          o.samples_per_rev, &rec, nullptr, &peaks).ok) {
      p.features = ExtractFeatures(rec, FeatureOptions{});
      p.features.pp_x = peaks.pp_x();
      p.features.pp_y = peaks.pp_y();
    }
  }
}

}  // namespace

std::string_view BifurcationName(BifurcationKind kind) {
  switch (kind) {
    case BifurcationKind::kNone: return "";
    case BifurcationKind::kFold: return "fold";
    case BifurcationKind::kPeriodDoubling: return "period-doubling";
    case BifurcationKind::kNeimarkSacker: return "neimark-sacker";
    case BifurcationKind::kGrazing: return "grazing";
  }
  return "";
}

bool ContinuationOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(min_step > 0 && initial_step >= min_step && max_step >= initial_step))
    return fail("steps must satisfy 0 < min_step <= initial_step <= max_step");
  if (max_points < 2) return fail("max_points must be >= 2");
  if (max_corrector_iterations < 1) return fail("max_corrector_iterations must be >= 1");
  if (!(speed_difference_rpm > 0)) return fail("speed_difference_rpm must be > 0");
  if (!(locate_rpm > 0)) return fail("locate_rpm must be > 0");
  if (settle_revs < 0 || sweep_settle_revs < 0) return fail("settle_revs must be >= 0");
  if (!(sweep_step_rpm > 0)) return fail("sweep_step_rpm must be > 0");
  if (samples_per_rev < 8) return fail("samples_per_rev must be >= 8");
  if (max_branches < 1) return fail("max_branches must be >= 1");
  return orbit.IsValid(why);
}

namespace {

// The orbit's state after k more revolutions (its cycle's k-th point at the keyphasor section).
bool Shifted(const Frame& f, const State& x, double v, int k, State* out) {
  PeriodicOrbitOptions one = f.orbit;
  one.period_revs = k;
  const ReturnMap r = EvaluateReturnMap(f.ModelAt(v), f.RpmAt(v), x, one, false);
  *out = r.image;
  return r.ok;
}

// A fold of a period-2n branch at a period-n orbit is where it branches off that orbit (its
// period doubling: a pitchfork of P^2n), no turning point.
bool AtShorterPeriod(const Frame& f, const Point& p) {
  const int n = p.orbit.period_revs;
  const double w = RpmToRadPerSec(f.RpmAt(p.u[4]));
  const State& x = p.orbit.state;
  const double r = std::max({std::hypot(x.x, x.vx / w), std::hypot(x.y, x.vy / w), 1e-6});
  for (int m = 1; m < n; ++m) {
    State y;
    if (n % m != 0 || !Shifted(f, x, p.u[4], m, &y)) continue;
    const double d = Eigen::Vector4d(y.x - x.x, y.y - x.y, (y.vx - x.vx) / w, (y.vy - x.vy) / w)
                         .cwiseAbs().maxCoeff();
    if (d < 1e-2 * r) return true;
  }
  return false;
}

// Whether a period-n branch has come back as its own copy shifted by k revolutions (it passed
// the period doubling it was born at and continues as the same orbits seen k revolutions on).
bool RevisitsShifted(const Frame& f, const std::vector<Vec5>& visited, const Point& p, double ds) {
  for (int k = 1; k < p.orbit.period_revs; ++k) {
    State y;
    if (Shifted(f, p.orbit.state, p.u[4], k, &y) && Revisits(visited, f.ToU(y, p.u[4]), ds)) return true;
  }
  return false;
}

// One pseudo-arclength step of length ds from cur: predictor along the tangent, corrector,
// refused when the correction or the turn of the tangent is too large. other: an iterate met
// another contact count than cur's.
bool TryStep(const Frame& f, const Point& cur, double ds, Point* next, bool* other,
             std::string* why) {
  const Vec5 pred = cur.u + ds * cur.tangent;
  why->clear();
  return Correct(f, pred, cur.tangent, next, why, cur.orbit.contacts_per_period, other) &&
         (next->u - pred).norm() <= f.o.max_correction * ds &&
         next->tangent.dot(cur.tangent) >= f.o.min_tangent_cosine;
}

// The bifurcations between cur and next, located, into the branch (those inside the range).
void AddCrossings(const Frame& f, const Point& cur, const Point& next, double ds, double lo,
                  double hi, Branch* branch) {
  bool grazing = false;
  for (Crossing& c : FindCrossings(f, cur, next, ds)) {
    grazing = grazing || c.kind == BifurcationKind::kGrazing;
    if (c.kind == BifurcationKind::kFold && c.point.orbit.period_revs > 1 && AtShorterPeriod(f, c.point))
      c.kind = BifurcationKind::kPeriodDoubling;
    else if (c.kind == BifurcationKind::kFold && !OddCountChange(f, cur, next))
      continue;  // the tangent turned at a corner with no multiplier through +1
    if (c.point.u[4] >= lo && c.point.u[4] <= hi) branch->points.push_back(ToBranchPoint(f, c.point, c.kind));
  }
  // Across a corner the grazing cannot always be located: the point before it is marked.
  if (f.o.detect_grazing && !grazing &&
      cur.orbit.contacts_per_period != next.orbit.contacts_per_period &&
      branch->points.back().bifurcation == BifurcationKind::kNone)
    branch->points.back().bifurcation = BifurcationKind::kGrazing;
}

// Why a branch ends where the step fell below min_step. At a corner (a stiff contact begins or
// ends: the branch turns by nearly a right angle) its last point is marked grazing, and
// TraceBranches joins it to the piece that starts on the other side.
void EndAtFailedStep(const std::string& at, bool corner, const std::string& why, Branch* branch) {
  if (corner) {
    branch->points.back().bifurcation = BifurcationKind::kGrazing;
    branch->end = "a grazing corner at " + at;
  } else {
    branch->end = "a step below the minimum failed near " + at + (why.empty() ? "" : ": " + why);
  }
}


// The branch through a converged orbit at v_start, toward increasing (direction = +1) or
// decreasing v, until it leaves [lo, hi], closes on itself, stalls or a step below min_step fails.
Branch Continue(const Frame& f, const PeriodicOrbit& start, double v_start, int direction,
                double lo_rpm, double hi_rpm) {
  const ContinuationOptions& options = f.o;
  Branch branch;
  branch.period_revs = start.period_revs;
  Point cur;
  std::string why;
  if (!start.converged || !StartPoint(f, start, v_start, direction, &cur, &why)) {
    branch.end = "no start: " + (start.converged ? why : start.message);
    return branch;
  }
  branch.points.push_back(ToBranchPoint(f, cur, BifurcationKind::kNone));
  std::vector<Vec5> visited = {cur.u};
  double ds = options.initial_step;
  int stalled = 0;      // consecutive steps below 100 min_step
  bool corner = false;  // a failed step since the last success met another contact count
  for (int n = 0; n < options.max_points && branch.end.empty(); ++n) {
    Point next;
    bool other = false;
    if (!TryStep(f, cur, ds, &next, &other, &why)) {
      corner = corner || other;
      ds *= 0.5;
      if (ds < options.min_step) EndAtFailedStep(f.Where(cur.u[4]), corner, why, &branch);
      continue;
    }
    corner = false;
    AddCrossings(f, cur, next, ds, lo_rpm, hi_rpm, &branch);
    if (next.u[4] > hi_rpm || next.u[4] < lo_rpm) {
      const double boundary = next.u[4] > hi_rpm ? hi_rpm : lo_rpm;
      Point edge;
      if (ClipToBoundary(f, cur, next, boundary, &edge))
        branch.points.push_back(ToBranchPoint(f, edge, BifurcationKind::kNone));
      branch.end = "left the range at " + f.Where(boundary);
      break;
    }
    branch.points.push_back(ToBranchPoint(f, next, BifurcationKind::kNone));
    // Near a corner the steps can stay tiny: a branch that crawls there for long ends (a
    // grazing sliding along the stop held it for thousands of steps).
    stalled = ds < 100 * options.min_step ? stalled + 1 : 0;
    if (Revisits(visited, next.u, ds)) {
      branch.end = "closed on itself near " + f.Where(next.u[4]);
    } else if (branch.period_revs > 1 && RevisitsShifted(f, visited, next, ds)) {
      branch.end = "back as its own orbits shifted in revolutions near " + f.Where(next.u[4]);
    } else if (stalled > 100) {
      branch.end = "stalled near " + f.Where(next.u[4]);
      if (branch.points.back().bifurcation == BifurcationKind::kNone)
        branch.points.back().bifurcation = BifurcationKind::kGrazing;
    }
    visited.push_back(next.u);
    cur = next;
    if (next.iterations <= 3) ds = std::min(1.5 * ds, options.max_step);
    if (next.iterations >= 6) ds *= 0.7;
  }
  if (branch.end.empty()) branch.end = "max_points reached";
  AddFeatures(f, &branch);
  return branch;
}

}  // namespace

Branch ContinueBranch(const Model& model, const PeriodicOrbit& start, int direction, double lo_rpm,
                      double hi_rpm, const ContinuationOptions& options) {
  Frame f{model, options, options.orbit, RpmToRadPerSec(start.speed_rpm)};
  f.orbit.period_revs = start.period_revs;
  return Continue(f, start, start.speed_rpm, direction, lo_rpm, hi_rpm);
}

Branch ContinueParameter(const Model& model, const std::string& name, double lo, double hi,
                         const PeriodicOrbit& start, int direction,
                         const ContinuationOptions& options) {
  Frame f{model, options, options.orbit, RpmToRadPerSec(start.speed_rpm)};
  f.orbit.period_revs = start.period_revs;
  f.param = name;
  f.rpm = start.speed_rpm;
  // v spans the range in 1000 units: a step weighs a thousandth of the range as 1 um of orbit.
  f.scale = std::abs(hi - lo) / 1000.0;
  Model m = model;
  const double* value = FindParameter(m, name);
  if (!value || !(f.scale > 0)) {
    Branch b;
    b.end = "no start: unknown parameter '" + name + "' or an empty range";
    return b;
  }
  return Continue(f, start, *value / f.scale, direction, std::min(lo, hi) / f.scale,
                  std::max(lo, hi) / f.scale);
}

namespace {

// A settled point of a seeding sweep: the state at a keyphasor mark and the motion's period.
struct SweepState {
  double rpm = 0.0;
  State s;
  int period = 0;  // 0: not periodic (no seed)
};

// A stepped sweep from rest (or the Jeffcott steady state) at its first speed (settle_revs
// there), carrying the state from speed to speed as SteppedSweep does, keeping each speed's
// settled state.
bool SeedSweep(const Model& model, const std::vector<double>& speeds, const ContinuationOptions& o,
               std::vector<SweepState>* out, std::string* why,
               StartState start = StartState::kRest) {
  Phase ph;
  SimulationStatus st = Settle(model, speeds.front(), start, o.settle_revs,
                               o.orbit.integrator, &ph);
  SweepOptions so;
  so.settle_revs = o.sweep_settle_revs;
  so.measure_revs = 24;
  so.samples_per_rev = o.samples_per_rev;
  so.integrator = o.orbit.integrator;
  so.features.period_tolerance = 1e-4;
  for (size_t i = 0; st.ok && i < speeds.size(); ++i) {
    std::vector<SweepPoint> pts;
    st = SteppedSweep(model, {speeds[i]}, so, &ph, &pts);
    if (st.ok) out->push_back({speeds[i], ph.s, pts.front().features.period});
  }
  if (!st.ok) *why = st.message;
  return st.ok;
}

double Radius(const State& s, double w) {
  return std::max({std::hypot(s.x, s.vx / w), std::hypot(s.y, s.vy / w), 1e-6});
}

// |a - b| with velocities / omega, m.
// The state interpolated linearly in speed at rpm on the branch's segment [i, i + 1]; false when
// the segment does not straddle rpm.
bool StateOnSegment(const Branch& b, size_t i, double rpm, State* g) {
  const PeriodicOrbit& p = b.points[i].orbit;
  const PeriodicOrbit& q = b.points[i + 1].orbit;
  if ((p.speed_rpm - rpm) * (q.speed_rpm - rpm) > 0) return false;
  const double s = q.speed_rpm == p.speed_rpm ? 0.0 : (rpm - p.speed_rpm) / (q.speed_rpm - p.speed_rpm);
  *g = {p.state.x + s * (q.state.x - p.state.x), p.state.y + s * (q.state.y - p.state.y),
        p.state.vx + s * (q.state.vx - p.state.vx), p.state.vy + s * (q.state.vy - p.state.vy)};
  return true;
}

double Distance(const State& a, const State& b, double w) {
  return Eigen::Vector4d(a.x - b.x, a.y - b.y, (a.vx - b.vx) / w, (a.vy - b.vy) / w)
      .cwiseAbs().maxCoeff();
}

// The branch already traced that an orbit lies on, or 0: on a segment that straddles its speed,
// the orbit there (Newton from the interpolated state) is the same orbit.
int OnTracedBranch(const Model& model, const std::vector<Branch>& branches,
                   const PeriodicOrbit& orb, const PeriodicOrbitOptions& po) {
  const double w = RpmToRadPerSec(orb.speed_rpm);
  const double r = Radius(orb.state, w);
  for (const Branch& b : branches) {
    if (b.period_revs != orb.period_revs) continue;
    for (size_t i = 0; i + 1 < b.points.size(); ++i) {
      State g;
      if (!StateOnSegment(b, i, orb.speed_rpm, &g)) continue;
      if (Distance(g, orb.state, w) > 0.05 * r) continue;
      const PeriodicOrbit there = FindPeriodicOrbit(model, orb.speed_rpm, g, po);
      if (there.converged && Distance(there.state, orb.state, w) < 1e-5 * r) return b.id;
    }
  }
  return 0;
}

// A period-n orbit is n fixed points of P^n, one per revolution of its cycle: whether one of the
// others (P^k(x), k = 1..n-1) lies on a branch already traced.
bool ShiftOnTracedBranch(const Model& model, const std::vector<Branch>& branches,
                         const PeriodicOrbit& orb, const PeriodicOrbitOptions& po) {
  PeriodicOrbitOptions one = po;
  one.period_revs = 1;
  PeriodicOrbit shifted = orb;
  for (int k = 1; k < orb.period_revs; ++k) {
    const ReturnMap r = EvaluateReturnMap(model, orb.speed_rpm, shifted.state, one, false);
    if (!r.ok) return false;
    shifted.state = r.image;
    if (OnTracedBranch(model, branches, shifted, po)) return true;
  }
  return false;
}

// Newton on P^n also converges to an orbit of a period dividing n: the smallest such period,
// the orbit solved again with it (po->period_revs set to it).
PeriodicOrbit MinimalPeriod(const Model& model, const PeriodicOrbit& orb, PeriodicOrbitOptions* po) {
  if (!orb.converged) return orb;
  const double w = RpmToRadPerSec(orb.speed_rpm);
  for (int m = 1; m < orb.period_revs; ++m) {
    if (orb.period_revs % m != 0) continue;
    PeriodicOrbitOptions pm = *po;
    pm.period_revs = m;
    const ReturnMap r = EvaluateReturnMap(model, orb.speed_rpm, orb.state, pm, false);
    if (!r.ok || Distance(r.image, orb.state, w) > 1e-6 * Radius(orb.state, w)) continue;
    const PeriodicOrbit again = FindPeriodicOrbit(model, orb.speed_rpm, orb.state, pm);
    if (again.converged) {
      *po = pm;
      return again;
    }
  }
  return orb;
}

// Whether a branch followed from its seed came round a closed loop (an isola) back to the seed
// or to the seed's orbit shifted in revolutions (same pk-pk), travelling as it left: the other
// direction would trace the same loop again and mark each of its bifurcations twice. A branch
// that passed the doubling it was born at and came back shifted arrives travelling the other way.
bool RoundTheLoop(const Branch& b, const ContinuationOptions& o) {
  if (b.points.size() < 3 || (b.end.rfind("closed on itself", 0) != 0 &&
                              b.end.rfind("back as its own orbits shifted", 0) != 0))
    return false;
  const BranchPoint& s = b.points.front();
  const BranchPoint& e = b.points.back();
  const double gap = std::hypot(e.orbit.speed_rpm - s.orbit.speed_rpm,
                                1e6 * (e.features.pp_x - s.features.pp_x),
                                1e6 * (e.features.pp_y - s.features.pp_y));  // (rpm, um) as the arclength
  return gap < 2 * o.max_step && e.speed_tangent * s.speed_tangent > 0;
}

// The piece of branch through a seed: followed both ways in speed (only inward at a range end;
// one way only when that closes a loop) and put in one arclength order.
Branch TracePiece(const Model& model, const PeriodicOrbit& seed, double lo, double hi,
                  const ContinuationOptions& o) {
  Branch down, up;
  if (seed.speed_rpm > lo) down = ContinueBranch(model, seed, -1, lo, hi, o);
  if (seed.speed_rpm < hi && !RoundTheLoop(down, o)) up = ContinueBranch(model, seed, +1, lo, hi, o);
  Branch piece;
  piece.period_revs = seed.period_revs;
  piece.points.assign(down.points.rbegin(), down.points.rend());
  for (BranchPoint& p : piece.points) p.speed_tangent = -p.speed_tangent;
  if (!piece.points.empty() && !up.points.empty()) piece.points.pop_back();  // the seed twice
  piece.points.insert(piece.points.end(), up.points.begin(), up.points.end());
  piece.end = (down.end.empty() ? "" : "down: " + down.end) +
              (down.end.empty() || up.end.empty() ? "" : "; ") + (up.end.empty() ? "" : "up: " + up.end);
  return piece;
}

// Whether an orbit lies on a branch: within tol of the state interpolated in speed on a
// segment that straddles its speed (velocities / omega).
bool NearBranch(const PeriodicOrbit& orb, const Branch& b, double tol) {
  const double w = RpmToRadPerSec(orb.speed_rpm);
  for (size_t i = 0; i + 1 < b.points.size(); ++i) {
    State g;
    if (!StateOnSegment(b, i, orb.speed_rpm, &g)) continue;
    if (Distance(g, orb.state, w) <= tol * Radius(orb.state, w)) return true;
  }
  return false;
}

// A piece traced first may end at a corner that a later piece crossed: then it is part of that
// piece (its ends and middle on it), and dropped.
void DropContainedPieces(std::vector<Branch>* pieces) {
  for (size_t i = 0; i < pieces->size(); ++i) {
    const Branch& a = (*pieces)[i];
    for (size_t j = 0; j < pieces->size(); ++j) {
      const Branch& b = (*pieces)[j];
      if (i == j || a.period_revs != b.period_revs || b.points.size() < a.points.size()) continue;
      const auto& pts = a.points;
      if (NearBranch(pts.front().orbit, b, 1e-2) && NearBranch(pts[pts.size() / 2].orbit, b, 1e-2) &&
          NearBranch(pts.back().orbit, b, 1e-2)) {
        pieces->erase(pieces->begin() + i);
        --i;
        break;
      }
    }
  }
}

// Pieces that end on the same grazing orbit (each stopped at the corner from its side) are one
// branch: joined there, the junction a fold where the branch turns back in speed and a real
// multiplier is outside the unit circle on one side only (two orbits that meet and vanish have
// det(I - M) of opposite signs); otherwise it stays a grazing corner.
bool JoinAtCorner(const PeriodicOrbitOptions& o, std::vector<Branch>* pieces) {
  for (size_t i = 0; i < pieces->size(); ++i) {
    for (size_t j = 0; j < pieces->size(); ++j) {
      Branch& a = (*pieces)[i];
      Branch& b = (*pieces)[j];
      if (i == j || a.period_revs != b.period_revs || a.points.size() < 2 || b.points.size() < 2)
        continue;
      for (int flip_a = 0; flip_a < 2; ++flip_a) {
        for (int flip_b = 0; flip_b < 2; ++flip_b) {
          const BranchPoint& ea = flip_a ? a.points.front() : a.points.back();
          const BranchPoint& eb = flip_b ? b.points.back() : b.points.front();
          const double w = RpmToRadPerSec(ea.orbit.speed_rpm);
          if (ea.bifurcation != BifurcationKind::kGrazing || eb.bifurcation != BifurcationKind::kGrazing ||
              std::abs(ea.orbit.speed_rpm - eb.orbit.speed_rpm) > 0.1 ||
              Distance(ea.orbit.state, eb.orbit.state, w) > 1e-3 * Radius(ea.orbit.state, w) + 0.5e-6)
            continue;
          auto reverse = [](Branch* x) {
            std::reverse(x->points.begin(), x->points.end());
            for (BranchPoint& p : x->points) p.speed_tangent = -p.speed_tangent;
          };
          if (flip_a) reverse(&a);
          if (flip_b) reverse(&b);
          const auto& pa = a.points[a.points.size() - 2].orbit;
          const double before = a.points.back().orbit.speed_rpm - pa.speed_rpm;
          const double after = b.points[1].orbit.speed_rpm - b.points[0].orbit.speed_rpm;
          const int change = Outside(o, pa) - Outside(o, b.points[1].orbit);
          if (before * after < 0 && change % 2 != 0) a.points.back().bifurcation = BifurcationKind::kFold;
          b.points.front().bifurcation = BifurcationKind::kNone;
          a.points.insert(a.points.end(), b.points.begin() + 1, b.points.end());
          a.end += "; joined at " + Rpm(b.points.front().orbit.speed_rpm);
          pieces->erase(pieces->begin() + j);
          return true;
        }
      }
    }
  }
  return false;
}

// The orbit on the far side of a grazing corner where a piece ended: Newton at a speed just
// beside the corner from its state pushed into (or out of) contact, accepted when its contact
// count differs and it lies on no piece yet.
bool CrossCorner(const Model& model, const BranchPoint& end, const std::vector<Branch>& pieces,
                 const ContinuationOptions& o, PeriodicOrbit* out) {
  PeriodicOrbitOptions po = o.orbit;
  po.period_revs = end.orbit.period_revs;
  for (double dr : {0.1, -0.1, 1.0, -1.0}) {
    for (double push : {1e-3, 1e-2, -1e-3}) {
      State g = end.orbit.state;
      g.x *= 1 + push;
      g.y *= 1 + push;
      g.vx *= 1 + push;
      g.vy *= 1 + push;
      const PeriodicOrbit orb = FindPeriodicOrbit(model, end.orbit.speed_rpm + dr, g, po);
      if (!orb.converged || orb.contacts_per_period == end.orbit.contacts_per_period) continue;
      bool known = false;
      for (const Branch& b : pieces) known = known || NearBranch(orb, b, 1e-3);
      if (!known) {
        *out = orb;
        return true;
      }
    }
  }
  return false;
}

// Pieces from the far side of every corner that ends a piece, until none is new.
void TraceAcrossCorners(const Model& model, double lo, double hi, const ContinuationOptions& o,
                        std::vector<Branch>* pieces) {
  for (size_t i = 0; i < pieces->size() && pieces->size() < 16; ++i) {
    for (int side = 0; side < 2; ++side) {
      const Branch& b = (*pieces)[i];
      const BranchPoint& e = side ? b.points.back() : b.points.front();
      PeriodicOrbit orb;
      if (e.bifurcation != BifurcationKind::kGrazing || !CrossCorner(model, e, *pieces, o, &orb))
        continue;
      Branch piece = TracePiece(model, orb, lo, hi, o);
      if (!piece.points.empty()) pieces->push_back(std::move(piece));
    }
  }
}

}  // namespace

namespace {

// The eigenvector of M for the real multiplier nearest -1, in the continuation's scaled
// coordinates (um, velocities / w in um), unit length; false when no multiplier is near -1.
bool FlipDirection(const PeriodicOrbit& pd, double w, Eigen::Vector4d* v) {
  Eigen::EigenSolver<Eigen::Matrix4d> es(pd.monodromy);
  int best = -1;
  for (int i = 0; i < 4; ++i) {
    const double off = std::abs(es.eigenvalues()[i] + 1.0);
    if (off < 0.05 && (best < 0 || off < std::abs(es.eigenvalues()[best] + 1.0))) best = i;
  }
  if (best < 0) return false;
  const Eigen::Vector4d S(1e6, 1e6, 1e6 / w, 1e6 / w);
  *v = S.cwiseProduct(es.eigenvectors().col(best).real());
  if (!(v->norm() > 0)) return false;
  *v /= v->norm();
  return true;
}

// The period-2n orbit born at a period doubling of a period-n branch: Newton on P^2n from the
// period-n orbit displaced along the flip eigenvector v (scaled coordinates), at a speed a
// little past the doubling on the side where the period-n orbit is unstable (a supercritical
// doubling) and then on the other side (subcritical). Accepted when its minimal period is 2n
// (Newton did not fall back onto the period-n orbit, also a fixed point of P^2n).
bool SwitchAt(const Model& model, const Branch& b, size_t k, const Eigen::Vector4d& v,
              const ContinuationOptions& o, PeriodicOrbit* out) {
  const PeriodicOrbit& pd = b.points[k].orbit;
  const double w = RpmToRadPerSec(pd.speed_rpm);
  // The side where the period-n orbit is unstable: the neighbour on the branch that is.
  double unstable_side = 1;
  for (size_t j : {k - 1, k + 1}) {
    if (j < b.points.size() && !b.points[j].orbit.stable && b.points[j].orbit.speed_rpm != pd.speed_rpm)
      unstable_side = b.points[j].orbit.speed_rpm > pd.speed_rpm ? 1 : -1;
  }
  PeriodicOrbitOptions pn = o.orbit, p2n = o.orbit;
  pn.period_revs = pd.period_revs;
  p2n.period_revs = 2 * pd.period_revs;
  const double r_um = 1e6 * Radius(pd.state, w);
  for (double side : {unstable_side, -unstable_side}) {
    for (double dr : {1.0, 4.0}) {
      const double rpm = pd.speed_rpm + side * dr;
      const PeriodicOrbit base = FindPeriodicOrbit(model, rpm, pd.state, pn);
      const State& x = base.converged ? base.state : pd.state;
      for (double eps : {0.02, 0.1}) {
        for (double sign : {1.0, -1.0}) {
          const double a = sign * eps * r_um * 1e-6;  // m
          const State g{x.x + a * v[0], x.y + a * v[1], x.vx + a * v[2] * w, x.vy + a * v[3] * w};
          PeriodicOrbitOptions po = p2n;
          const PeriodicOrbit orb = MinimalPeriod(model, FindPeriodicOrbit(model, rpm, g, po), &po);
          if (orb.converged && orb.period_revs == p2n.period_revs) {
            *out = orb;
            return true;
          }
        }
      }
    }
  }
  return false;
}

// Whether an orbit of a period-n branch repeats after fewer revolutions: the orbit the branch
// was born from, which the continuation can follow on as fixed points of P^n.
bool ShorterPeriod(const Model& model, const PeriodicOrbit& orb, const PeriodicOrbitOptions& o) {
  const double w = RpmToRadPerSec(orb.speed_rpm);
  PeriodicOrbitOptions pm = o;
  for (int m = 1; m < orb.period_revs; ++m) {
    if (orb.period_revs % m != 0) continue;
    pm.period_revs = m;
    const ReturnMap r = EvaluateReturnMap(model, orb.speed_rpm, orb.state, pm, false);
    if (r.ok && Distance(r.image, orb.state, w) < 1e-6 * Radius(orb.state, w)) return true;
  }
  return false;
}

// A switched piece without the parts where it runs on as its shorter-period orbit: the runs of
// genuine period-n points, each keeping the shorter-period point that joins it to its doubling.
void AddGenuineRuns(const Model& model, const Branch& piece, const ContinuationOptions& o,
                    std::vector<Branch>* out) {
  const size_t n = piece.points.size();
  std::vector<bool> genuine(n), keep(n);
  for (size_t i = 0; i < n; ++i) genuine[i] = !ShorterPeriod(model, piece.points[i].orbit, o.orbit);
  for (size_t i = 0; i < n; ++i)
    keep[i] = genuine[i] || (i > 0 && genuine[i - 1]) || (i + 1 < n && genuine[i + 1]);
  for (size_t i = 0; i < n;) {
    if (!keep[i]) {
      ++i;
      continue;
    }
    Branch run;
    run.period_revs = piece.period_revs;
    run.end = piece.end;
    for (; i < n && keep[i]; ++i) run.points.push_back(piece.points[i]);
    if (run.points.size() > 1) out->push_back(std::move(run));
  }
}

// The branch through an orbit switched onto, continued across its grazing corners and joined
// there as TraceBranches does for the seeded pieces; a piece across a corner that starts on a
// branch of the set already, or on a shorter-period orbit, is left out.
std::vector<Branch> SwitchedPieces(const Model& model, double lo, double hi,
                                   const ContinuationOptions& o, const std::vector<Branch>& set,
                                   const PeriodicOrbit& orb) {
  std::vector<Branch> local;
  AddGenuineRuns(model, TracePiece(model, orb, lo, hi, o), o, &local);
  PeriodicOrbitOptions po = o.orbit;
  for (size_t i = 0; i < local.size() && local.size() < 8; ++i) {
    for (int side = 0; side < 2; ++side) {
      const BranchPoint& e = side ? local[i].points.back() : local[i].points.front();
      PeriodicOrbit across;
      if (e.bifurcation != BifurcationKind::kGrazing || !CrossCorner(model, e, local, o, &across)) continue;
      po.period_revs = across.period_revs;
      if (ShorterPeriod(model, across, o.orbit) || OnTracedBranch(model, set, across, po) ||
          ShiftOnTracedBranch(model, set, across, po))
        continue;
      AddGenuineRuns(model, TracePiece(model, across, lo, hi, o), o, &local);
    }
  }
  DropContainedPieces(&local);
  while (JoinAtCorner(o.orbit, &local)) {
  }
  return local;
}

// Branch switching at every located period doubling (the branches switched onto included, so a
// cascade is followed), until no doubling is left or max_branches branches are traced.
void SwitchAtPeriodDoublings(const Model& model, double lo, double hi, const ContinuationOptions& o,
                             BranchSet* set) {
  std::vector<Branch>& branches = set->branches;
  for (size_t i = 0; i < branches.size(); ++i) {
    for (size_t k = 0; k < branches[i].points.size(); ++k) {
      if (branches[i].points[k].bifurcation != BifurcationKind::kPeriodDoubling) continue;
      const double at = branches[i].points[k].orbit.speed_rpm;
      if (static_cast<int>(branches.size()) >= o.max_branches) {
        set->notes.push_back("max_branches (" + std::to_string(o.max_branches) +
                             ") reached: no switching at the period doubling at " + Rpm(at) +
                             " of branch " + std::to_string(branches[i].id));
        return;
      }
      // A doubling marked where a period-2n branch meets its period-n orbit has no flip (M has
      // +1 there); one through a grazing neither (the multiplier jumps past -1 at the contact).
      Eigen::Vector4d v;
      const PeriodicOrbit pd = branches[i].points[k].orbit;  // a copy: branches grows below
      if (!FlipDirection(pd, RpmToRadPerSec(at), &v)) {
        bool plus_one = false;
        for (const auto& mu : pd.multipliers) plus_one = plus_one || std::abs(mu - 1.0) < 0.05;
        if (!plus_one && !ShorterPeriod(model, pd, o.orbit))
          set->notes.push_back("no multiplier near -1 at the period doubling at " + Rpm(at) +
                               " of branch " + std::to_string(branches[i].id) +
                               " (it jumps there, at a grazing?): no switching");
        continue;
      }
      PeriodicOrbit orb;
      if (!SwitchAt(model, branches[i], k, v, o, &orb)) {
        set->notes.push_back("no period-" + std::to_string(2 * branches[i].period_revs) +
                             " orbit found at the period doubling at " + Rpm(at) + " of branch " +
                             std::to_string(branches[i].id));
        continue;
      }
      PeriodicOrbitOptions po = o.orbit;
      po.period_revs = orb.period_revs;
      if (OnTracedBranch(model, branches, orb, po) || ShiftOnTracedBranch(model, branches, orb, po))
        continue;
      const int parent = branches[i].id;
      for (Branch& b : SwitchedPieces(model, lo, hi, o, branches, orb)) {
        b.id = static_cast<int>(branches.size()) + 1;
        b.from_branch = parent;
        b.from_rpm = at;
        b.end = "switched from branch " + std::to_string(parent) + " at the period doubling at " +
                Rpm(at) + (b.end.empty() ? "" : "; " + b.end);
        branches.push_back(std::move(b));
      }
    }
  }
}

}  // namespace

BranchSet TraceBranches(const Model& model, double from_rpm, double to_rpm,
                        const ContinuationOptions& options) {
  BranchSet set;
  std::string why;
  if (!options.IsValid(&why) || !model.IsValid(&why)) {
    set.message = why;
    return set;
  }
  const double lo = std::min(from_rpm, to_rpm), hi = std::max(from_rpm, to_rpm);
  std::vector<double> up;
  for (int i = 0; lo + i * options.sweep_step_rpm < hi - 1e-9; ++i) up.push_back(lo + i * options.sweep_step_rpm);
  up.push_back(hi);
  std::vector<double> down(up.rbegin(), up.rend());
  std::vector<SweepState> seeds;
  for (StartState start : {StartState::kRest, StartState::kLinear}) {
    if (start == StartState::kLinear && !options.seed_from_linear) continue;
    for (const std::vector<double>* speeds : {&up, &down}) {
      if (!SeedSweep(model, *speeds, options, &seeds, &why, start))
        set.notes.push_back("a seeding sweep from " + Rpm(speeds->front()) +
                            (start == StartState::kRest ? " (from rest)" : " (steady state)") +
                            " failed: " + why);
    }
  }
  std::vector<Branch> pieces;
  for (const SweepState& sw : seeds) {
    const std::string at = Rpm(sw.rpm);
    if (sw.period == 0) {
      set.notes.push_back("the sweep's motion at " + at + " is not periodic: no branch from it");
      continue;
    }
    PeriodicOrbitOptions po = options.orbit;
    po.period_revs = sw.period;
    const PeriodicOrbit orb = MinimalPeriod(model, FindPeriodicOrbit(model, sw.rpm, sw.s, po), &po);
    if (!orb.converged) {
      set.notes.push_back("no period-" + std::to_string(sw.period) + " orbit from the sweep at " + at +
                          ": " + orb.message);
      continue;
    }
    if (OnTracedBranch(model, pieces, orb, po) || ShiftOnTracedBranch(model, pieces, orb, po)) continue;
    Branch b = TracePiece(model, orb, lo, hi, options);
    b.id = static_cast<int>(pieces.size()) + 1;
    if (!b.points.empty()) pieces.push_back(std::move(b));
  }
  TraceAcrossCorners(model, lo, hi, options, &pieces);
  DropContainedPieces(&pieces);
  while (JoinAtCorner(options.orbit, &pieces)) {
  }
  for (size_t i = 0; i < pieces.size(); ++i) pieces[i].id = static_cast<int>(i) + 1;
  set.branches = std::move(pieces);
  if (options.switch_period_doubling) SwitchAtPeriodDoublings(model, lo, hi, options, &set);
  set.ok = !set.branches.empty();
  if (!set.ok) set.message = set.notes.empty() ? "no branch" : set.notes.front();
  return set;
}

namespace {

// Whether an orbit at a parameter value lies on a parameter branch (as NearBranch, in the
// parameter instead of the speed).
bool NearParameterBranch(const PeriodicOrbit& orb, double value, const Branch& b, double tol) {
  const double w = RpmToRadPerSec(orb.speed_rpm);
  for (size_t i = 0; i + 1 < b.points.size(); ++i) {
    const BranchPoint& p = b.points[i];
    const BranchPoint& q = b.points[i + 1];
    if ((p.parameter - value) * (q.parameter - value) > 0 || p.orbit.period_revs != orb.period_revs)
      continue;
    const double s = q.parameter == p.parameter ? 0.0 : (value - p.parameter) / (q.parameter - p.parameter);
    const State& a = p.orbit.state;
    const State& c = q.orbit.state;
    const State g{a.x + s * (c.x - a.x), a.y + s * (c.y - a.y), a.vx + s * (c.vx - a.vx),
                  a.vy + s * (c.vy - a.vy)};
    if (Distance(g, orb.state, w) <= tol * Radius(orb.state, w)) return true;
  }
  return false;
}

// Seeds of a parameter continuation at one end value: the motion settled from rest at the speed,
// and the motion a stepped run-up from rest at 0.6 of the speed arrives with.
std::vector<SweepState> ParameterSeeds(const Model& m, double rpm, const ContinuationOptions& o,
                                       std::vector<std::string>* notes) {
  std::vector<SweepState> seeds;
  std::string why;
  if (!SeedSweep(m, {rpm}, o, &seeds, &why)) notes->push_back("settling at " + Rpm(rpm) + " failed: " + why);
  std::vector<double> up;
  for (double s = 0.6 * rpm; s < rpm - 1e-9; s += o.sweep_step_rpm) up.push_back(s);
  up.push_back(rpm);
  std::vector<SweepState> run;
  if (!SeedSweep(m, up, o, &run, &why)) notes->push_back("a run-up to " + Rpm(rpm) + " failed: " + why);
  if (!run.empty()) seeds.push_back(run.back());
  return seeds;
}

}  // namespace

BranchSet TraceParameterBranches(const Model& model, double rpm, const std::string& name,
                                 double from, double to, const ContinuationOptions& options) {
  BranchSet set;
  std::string why;
  Model probe = model;
  if (!FindParameter(probe, name)) {
    set.message = "unknown parameter '" + name + "'";
    return set;
  }
  if (!options.IsValid(&why) || !model.IsValid(&why)) {
    set.message = why;
    return set;
  }
  const double lo = std::min(from, to), hi = std::max(from, to);
  for (const auto& [value, dir] : {std::pair{lo, 1}, std::pair{hi, -1}}) {
    Model m = model;
    *FindParameter(m, name) = value;
    if (!m.IsValid(&why)) {
      set.notes.push_back(name + " = " + std::to_string(value) + ": " + why);
      continue;
    }
    for (const SweepState& sw : ParameterSeeds(m, rpm, options, &set.notes)) {
      if (sw.period == 0) continue;
      PeriodicOrbitOptions po = options.orbit;
      po.period_revs = sw.period;
      const PeriodicOrbit orb = MinimalPeriod(m, FindPeriodicOrbit(m, rpm, sw.s, po), &po);
      bool known = !orb.converged;
      for (const Branch& b : set.branches) known = known || NearParameterBranch(orb, value, b, 1e-3);
      if (known) continue;
      Branch b = ContinueParameter(m, name, lo, hi, orb, dir, options);
      b.id = static_cast<int>(set.branches.size()) + 1;
      if (b.points.size() > 1) set.branches.push_back(std::move(b));
    }
  }
  set.ok = !set.branches.empty();
  if (!set.ok) set.message = set.notes.empty() ? "no branch" : set.notes.front();
  return set;
}

std::vector<DistinctBifurcation> DistinctBifurcations(const BranchSet& set, bool by_parameter,
                                                      double coord_tol, double pp_tol_m,
                                                      double pp_rel_tol) {
  std::vector<DistinctBifurcation> out;
  for (const Branch& b : set.branches) {
    for (const BranchPoint& p : b.points) {
      if (p.bifurcation == BifurcationKind::kNone) continue;
      const double at = by_parameter ? p.parameter : p.orbit.speed_rpm;
      auto same = [&](const DistinctBifurcation& d) {
        return d.kind == p.bifurcation && std::abs(d.coord - at) <= coord_tol &&
               std::abs(d.pp_x - p.features.pp_x) <= pp_tol_m + pp_rel_tol * d.pp_x &&
               std::abs(d.pp_y - p.features.pp_y) <= pp_tol_m + pp_rel_tol * d.pp_y;
      };
      auto it = std::find_if(out.begin(), out.end(), same);
      if (it == out.end()) {
        out.push_back({p.bifurcation, at, p.features.pp_x, p.features.pp_y, {b.id}});
      } else if (std::find(it->branches.begin(), it->branches.end(), b.id) == it->branches.end()) {
        it->branches.push_back(b.id);
        std::sort(it->branches.begin(), it->branches.end());
      }
    }
  }
  std::sort(out.begin(), out.end(), [](const DistinctBifurcation& a, const DistinctBifurcation& b) {
    return a.kind != b.kind ? a.kind < b.kind : a.coord < b.coord;
  });
  return out;
}

}  // namespace rubid
