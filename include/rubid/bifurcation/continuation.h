// Pseudo-arclength continuation of periodic orbits in speed (or in a model parameter at a fixed
// speed): the branch of period-n orbits as a curve in (orbit state, speed), followed through
// folds onto its unstable part and back, with its bifurcations detected and located (fold,
// period doubling, Neimark-Sacker, grazing).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "rubid/bifurcation/periodic_orbit.h"
#include "rubid/features/features.h"

namespace rubid {

enum class BifurcationKind {
  kNone,
  kFold,            // a real multiplier through +1: the branch turns back in speed (a jump)
  kPeriodDoubling,  // a real multiplier through -1: a period-2n orbit branches off
  kNeimarkSacker,   // a complex pair through |z| = 1: a quasi-periodic (torus) motion branches off
  kGrazing,         // the number of contacts per period changes (a contact appears or vanishes)
};
// "", "fold", "period-doubling", "neimark-sacker", "grazing".
std::string_view BifurcationName(BifurcationKind kind);

struct ContinuationOptions {
  PeriodicOrbitOptions orbit;  // Newton and integrator; period_revs is set per branch by its seed
  // Arclength is measured with positions and velocities / omega_0 in um (omega_0 the branch's
  // first speed) and the speed in rpm, so that 1 um of orbit weighs as 1 rpm of speed.
  double initial_step = 5.0;   // arclength of the first step, (um, rpm)
  double min_step = 1e-3;      // the branch ends (with a message) when a step this short fails
  double max_step = 25.0;      // longest step, (um, rpm)
  int max_points = 2000;       // computed points per branch (bifurcation points not counted)
  int max_corrector_iterations = 10;  // Newton iterations of one corrector
  // A corrector step is refused when it moves the point more than this fraction of the step
  // away from the prediction, or the tangent turns by more than acos(min_tangent_cosine).
  double max_correction = 0.5;        // -
  double min_tangent_cosine = 0.8;    // -
  double speed_difference_rpm = 0.01; // central difference in speed for dP/d(omega), rpm
  double locate_rpm = 0.1;     // bifurcations are located to this in speed, rpm
  bool detect_grazing = true;  // mark where the contacts per period change
  int settle_revs = 300;       // the seeding stepped sweeps: revolutions from rest at the first speed
  // Also seed from the same sweeps started on the Jeffcott steady state at each end: the branch
  // a run that ramps from a steady speed rides (a start from rest can kick it onto another).
  bool seed_from_linear = true;
  double sweep_step_rpm = 10.0;  // the seeding sweeps' speed step, rpm
  int sweep_settle_revs = 100;   // and their settling revolutions at each further speed
  int samples_per_rev = 128;   // one sampled period per point for its features
  // Branch switching: at every located period doubling of a period-n branch, the period-2n
  // branch born there is found (Newton from the orbit displaced along the flip eigenvector) and
  // traced, unless already traced; also at the doublings of the branches switched onto.
  bool switch_period_doubling = true;
  // No further switching once the set holds this many branches (a note says so); one switch
  // adds its branch's pieces across grazing corners together, so the set may end a few above.
  int max_branches = 12;
  bool IsValid(std::string* why) const;
};

struct BranchPoint {
  PeriodicOrbit orbit;           // speed, state at theta = 0, monodromy, multipliers, stability
  Features features;             // of one sampled period: pk-pk, 1X amplitude and phase (SI)
  double speed_tangent = 0.0;    // d(rpm)/d(arclength): its sign is the branch's direction in speed
                                 // (parameter continuation: in the parameter, per 1/1000 of the range)
  double parameter = 0.0;        // parameter continuation: the parameter's value (SI); else 0
  BifurcationKind bifurcation = BifurcationKind::kNone;
};

struct Branch {
  int id = 0;                    // 1, 2, ... in the order traced
  int period_revs = 1;
  std::vector<BranchPoint> points;  // in arclength order
  std::string end;               // why the branch ends ("left the range at 2000 rpm", ...)
  // A branch switched onto at a period doubling: the id of the branch it was born from (0: a
  // seeded branch) and the doubling's speed, rpm (the point marked period-doubling there).
  int from_branch = 0;
  double from_rpm = 0.0;
};

struct BranchSet {
  bool ok = false;
  std::string message;           // when !ok: why no branch could be traced
  std::vector<Branch> branches;
  std::vector<std::string> notes;  // seeds that gave no branch or joined one already traced
};

// One bifurcation of a set, however many branches mark it: a period doubling is marked on the
// branch it happens on and on the period-2n branch switched from it, at the same orbit.
struct DistinctBifurcation {
  BifurcationKind kind = BifurcationKind::kNone;
  double coord = 0.0;            // speed, rpm (parameter continuation: the parameter, SI)
  double pp_x = 0.0, pp_y = 0.0; // pk-pk of the orbit there, m
  std::vector<int> branches;     // ids of the branches that mark it, increasing
};

// The set's marked points (grazing included), one per distinct point: the same kind within
// coord_tol of the coordinate (speed in rpm, or the parameter in SI) and the same pk-pk within
// pp_tol_m + pp_rel_tol of it (x and y; a steep branch moves its pk-pk by several um within the
// 0.1 rpm a point is located to) are one point. By increasing coordinate within each kind,
// kinds in enum order.
std::vector<DistinctBifurcation> DistinctBifurcations(const BranchSet& set, bool by_parameter,
                                                      double coord_tol, double pp_tol_m,
                                                      double pp_rel_tol = 0.01);

// Follows the branch through a converged orbit from its speed in the direction of increasing
// (direction = +1) or decreasing (-1) speed, until it leaves [lo_rpm, hi_rpm] (its last point then
// on the boundary), closes on itself, or a step below min_step fails. Never throws on a failed
// simulation: the branch ends there with a message.
Branch ContinueBranch(const Model& model, const PeriodicOrbit& start, int direction, double lo_rpm,
                      double hi_rpm, const ContinuationOptions& options);

// The same at a fixed speed (start.speed_rpm) in a model parameter (ParameterNames(), model.h)
// over [lo, hi] (SI), from the model's value of it, at which start is an orbit. The arclength
// weighs a thousandth of the range like 1 um of orbit; locate_rpm and speed_difference_rpm
// apply in those units.
Branch ContinueParameter(const Model& model, const std::string& name, double lo, double hi,
                         const PeriodicOrbit& start, int direction,
                         const ContinuationOptions& options);

// Every branch a stepped sweep lands on: an up-sweep from rest at the low end and a down-sweep
// from rest at the high end (settle_revs at the first speed, then sweep_step_rpm steps), and the
// same two from the Jeffcott steady state (seed_from_linear), each
// speed's settled motion (its period read from it) a seed unless it lies on a branch already
// traced. Each seed is followed both ways across the range: through the folds, the unstable
// branches that join the stable ones come with it. Pieces that meet at a grazing corner (a stiff
// contact begins: the branch turns by nearly a right angle) are joined into one branch. With
// switch_period_doubling, the period-2n branches born at the located period doublings follow
// (Branch::from_branch), up to max_branches branches in all.
BranchSet TraceBranches(const Model& model, double from_rpm, double to_rpm,
                        const ContinuationOptions& options);

// Parameter continuation at a fixed speed over [from, to] (SI) of a model parameter: the
// branches through the motion settled from rest at the speed and through the one a stepped
// run-up from rest at 0.6 of the speed arrives with, at each end of the range, each followed
// across it (no corner joining: a branch ends at a grazing corner). BranchPoint::parameter
// holds the value.
BranchSet TraceParameterBranches(const Model& model, double rpm, const std::string& name,
                                 double from, double to, const ContinuationOptions& options);

}  // namespace rubid
