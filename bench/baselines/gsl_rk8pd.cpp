// GSL rk8pd (Prince-Dormand 8(9)), adaptive, with the side of every switching surface held over a
// step: a step whose end lies across a surface is cut back to the crossing, found by a GSL
// bracketing solver on the step fraction, so that no step straddles a switch.
#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <gsl/gsl_roots.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "baseline.h"
#include "rotor.h"

namespace rubid::bench {
namespace {

struct Context {
  const Rotor* rotor = nullptr;
  Side side;
  long rhs = 0;
};

int Func(double t, const double y[], double dydt[], void* params) {
  auto* c = static_cast<Context*>(params);
  c->rotor->Rhs(c->side, t, y, dydt);
  ++c->rhs;
  return GSL_SUCCESS;
}

class GslRk8pd : public Baseline {
 public:
  GslRk8pd(const Tolerances& tol, RootMethod root) : tol_(tol), root_method_(root) {
    step_ = gsl_odeiv2_step_alloc(gsl_odeiv2_step_rk8pd, 4);
    // D_i = 1 * atol_i + rtol |y_i|: rubid's per-component error scale.
    const double scale[4] = {tol.atol_position, tol.atol_position, tol.atol_velocity,
                             tol.atol_velocity};
    control_ = gsl_odeiv2_control_scaled_new(1.0, tol.rtol, 1.0, 0.0, scale, 4);
    root_ = gsl_root_fsolver_alloc(root == RootMethod::kBrent ? gsl_root_fsolver_brent
                                                              : gsl_root_fsolver_bisection);
  }
  ~GslRk8pd() override {
    gsl_root_fsolver_free(root_);
    gsl_odeiv2_control_free(control_);
    gsl_odeiv2_step_free(step_);
  }
  std::string name() const override {
    return root_method_ == RootMethod::kBrent ? "gsl_rk8pd" : "gsl_rk8pd_bisect";
  }

  HoldStatus Hold(const Model& model, double rpm, int settle, int measure, int spr, double u[4],
                  SynchronousRecord* record, HoldStats* stats) override {
    const Rotor r(model, rpm);
    const double period = 60.0 / rpm;
    const double t_end = (settle + measure) * period;
    const double hmax = tol_.max_step_revs * period;
    const long total = static_cast<long>(measure) * spr;
    record->samples_per_rev = spr;
    record->x.assign(total, 0.0);
    record->y.assign(total, 0.0);
    record->rpm.assign(measure, rpm);
    auto sample_time = [&](long i) { return (static_cast<double>(settle) * spr + i) * period / spr; };

    Context ctx;
    ctx.rotor = &r;
    ctx.side = r.SideOf(u);
    gsl_odeiv2_system sys{Func, nullptr, 4, &ctx};
    gsl_odeiv2_step_reset(step_);

    double t = 0.0, h = h_ > 0 ? h_ : hmax / 16;
    double y0[4], f0[4], y1[4], f1[4], yerr[4], g0[Rotor::kSurfaces], g1[Rotor::kSurfaces];
    std::copy(u, u + 4, y0);
    Func(t, y0, f0, &ctx);
    long next = 0;
    HoldStats local;

    // The state a fraction w of the step from (t, y0), and surface i's function there, oriented
    // to be <= 0 on the current side.
    struct Probe {
      GslRk8pd* self;
      gsl_odeiv2_system* sys;
      const Rotor* r;
      Context* ctx;
      double t, h, *y0, *f0;
      int surface;
    } probe{this, &sys, &r, &ctx, 0, 0, y0, f0, 0};
    auto oriented = [](int i, const Side& side, const double* g) {
      return Rotor::OnPositiveSide(i, side) ? -g[i] : g[i];
    };
    gsl_function G;
    G.params = &probe;
    G.function = [](double w, void* p) {
      auto* q = static_cast<Probe*>(p);
      double y[4], err[4], g[Rotor::kSurfaces];
      std::copy(q->y0, q->y0 + 4, y);
      gsl_odeiv2_step_apply(q->self->step_, q->t, w * q->h, y, err, q->f0, nullptr, q->sys);
      q->r->Surfaces(y, g);
      return Rotor::OnPositiveSide(q->surface, q->ctx->side) ? -g[q->surface] : g[q->surface];
    };

    while (t < t_end) {
      if (local.steps + local.rejected > 200000L * (settle + measure + 1)) {
        return {false, name() + ": step budget exceeded at " + std::to_string(rpm) + " rpm"};
      }
      h = std::min(h, hmax);
      if (t + h >= t_end - 1e-12 * period) h = t_end - t;
      std::copy(y0, y0 + 4, y1);
      if (gsl_odeiv2_step_apply(step_, t, h, y1, yerr, f0, f1, &sys) != GSL_SUCCESS) {
        return {false, name() + ": step failed at " + std::to_string(rpm) + " rpm"};
      }
      double h_next = h;
      if (gsl_odeiv2_control_hadjust(control_, step_, y1, yerr, f1, &h_next) ==
          GSL_ODEIV_HADJ_DEC) {
        h = h_next;
        ++local.rejected;
        continue;
      }
      // Earliest crossing of an active surface inside the step.
      r.Surfaces(y0, g0);
      r.Surfaces(y1, g1);
      double w_event = 2.0;
      int surface = -1;
      for (int i = 0; i < Rotor::kSurfaces; ++i) {
        if (!r.Active(i, ctx.side) || !(oriented(i, ctx.side, g1) > 0)) continue;
        if (oriented(i, ctx.side, g0) > 0) {  // already across at the start: switch now
          w_event = 0.0;
          surface = i;
          break;
        }
        probe.t = t;
        probe.h = h;
        probe.surface = i;
        const double w_tol = std::min(0.25, tol_.event_time * period / h);
        double lo = 0.0, hi = 1.0;
        if (!(oriented(i, ctx.side, g0) < 0)) {
          // On the surface (just switched there): bracket from a little way in, or cross at once
          // if the motion heads across (a chord of the dead band circle, say, exits in the step).
          lo = w_tol;
          if (G.function(lo, &probe) > 0) {
            if (lo < w_event) {
              w_event = lo;
              surface = i;
            }
            continue;
          }
        }
        gsl_root_fsolver_set(root_, &G, lo, hi);
        for (int it = 0; it < 200; ++it) {
          gsl_root_fsolver_iterate(root_);
          lo = gsl_root_fsolver_x_lower(root_);
          hi = gsl_root_fsolver_x_upper(root_);
          if (gsl_root_test_interval(lo, hi, w_tol, 0.0) == GSL_SUCCESS) break;
        }
        // The far end must lie across (it does unless the solver landed on an exact zero).
        if (!(G.function(hi, &probe) > 0)) hi = std::min(1.0, hi + w_tol);
        if (hi < w_event) {
          w_event = hi;  // the far end of the bracket: across the surface
          surface = i;
        }
      }
      double t1 = t + h;
      if (surface >= 0) {
        t1 = t + w_event * h;
        if (w_event > 0) {
          std::copy(y0, y0 + 4, y1);
          gsl_odeiv2_step_apply(step_, t, w_event * h, y1, yerr, f0, f1, &sys);
        } else {
          std::copy(y0, y0 + 4, y1);
          std::copy(f0, f0 + 4, f1);
        }
      } else if (h == t_end - t) {
        t1 = t_end;
      }
      const double hs = t1 - t;
      for (; next < total && sample_time(next) <= t1; ++next) {
        const double w = hs > 0 ? (sample_time(next) - t) / hs : 0.0;
        record->x[next] = QuinticHermite(y0[0], y0[2], f0[2], y1[0], y1[2], f1[2], hs, w);
        record->y[next] = QuinticHermite(y0[1], y0[3], f0[3], y1[1], y1[3], f1[3], hs, w);
      }
      t = t1;
      std::copy(y1, y1 + 4, y0);
      ++local.steps;
      if (surface >= 0) {
        // Cross to the other side of the surface, then restart the derivative there.
        Rotor::Cross(surface, Rotor::OnPositiveSide(surface, ctx.side) ? -1 : 1, &ctx.side);
        ++local.events;
        Func(t, y0, f0, &ctx);
      } else {
        std::copy(f1, f1 + 4, f0);
      }
      h = h_next;
      if (!(std::isfinite(y0[0]) && std::isfinite(y0[1]))) {
        return {false, name() + ": non-finite state at " + std::to_string(rpm) + " rpm"};
      }
    }
    std::copy(y0, y0 + 4, u);
    h_ = h;
    local.rhs = ctx.rhs;
    stats->steps += local.steps;
    stats->rejected += local.rejected;
    stats->rhs += local.rhs;
    stats->events += local.events;
    return {};
  }

 private:
  Tolerances tol_;
  RootMethod root_method_;
  gsl_odeiv2_step* step_ = nullptr;
  gsl_odeiv2_control* control_ = nullptr;
  gsl_root_fsolver* root_ = nullptr;
  double h_ = 0.0;  // step carried from hold to hold, as rubid's Phase::h
};

}  // namespace

std::unique_ptr<Baseline> MakeGslRk8pd(const Tolerances& tol, RootMethod root) {
  return std::make_unique<GslRk8pd>(tol, root);
}

}  // namespace rubid::bench
