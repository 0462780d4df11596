// SUNDIALS CVODE 6 with its root-finding on the switching surfaces: the side of every surface is
// held in the right-hand side, CVodeRootInit locates the crossings, and each root restarts the
// integrator (CVodeReInit) on the new side, as the CVODE guide prescribes for discontinuities.
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <cmath>
#include <stdexcept>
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

int Rhs(realtype t, N_Vector y, N_Vector ydot, void* data) {
  auto* c = static_cast<Context*>(data);
  c->rotor->Rhs(c->side, t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  ++c->rhs;
  return 0;
}

// Inactive surfaces get a constant of the current side's sign: they cannot cross.
int Roots(realtype, N_Vector y, realtype* g, void* data) {
  auto* c = static_cast<Context*>(data);
  c->rotor->Surfaces(N_VGetArrayPointer(y), g);
  for (int i = 0; i < Rotor::kSurfaces; ++i) {
    if (!c->rotor->Active(i, c->side)) g[i] = Rotor::OnPositiveSide(i, c->side) ? 1.0 : -1.0;
  }
  return 0;
}

// d(du/dt)/du on the current side: the shaft (or dead band), damping and contact spring.
int Jacobian(realtype, N_Vector y, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector,
             N_Vector) {
  const auto* c = static_cast<Context*>(data);
  const Rotor& p = *c->rotor;
  const double* u = N_VGetArrayPointer(y);
  double kxx = 0, kxy = 0, kyy = 0;  // stiffness of the shaft force (symmetric)
  if (p.db <= 0) {
    kxx = kyy = p.k;
  } else if (c->side.outside) {
    const double r = std::hypot(u[0], u[1]), r3 = r * r * r;
    kxx = p.k * (1 - p.db / r) + p.k * p.db * u[0] * u[0] / r3;
    kyy = p.k * (1 - p.db / r) + p.k * p.db * u[1] * u[1] / r3;
    kxy = p.k * p.db * u[0] * u[1] / r3;
  }
  // Contact: N = Kc (y - d) in y, friction -mu N slip in x.
  const double ky_contact = c->side.contact ? p.Kc : 0.0;
  const double kx_friction = c->side.contact ? p.mu * p.Kc * c->side.slip : 0.0;
  SUNMatZero(J);
  SM_ELEMENT_D(J, 0, 2) = 1.0;
  SM_ELEMENT_D(J, 1, 3) = 1.0;
  SM_ELEMENT_D(J, 2, 0) = -kxx / p.m;
  SM_ELEMENT_D(J, 2, 1) = -(kxy + kx_friction) / p.m;
  SM_ELEMENT_D(J, 2, 2) = -p.c / p.m;
  SM_ELEMENT_D(J, 3, 0) = -kxy / p.m;
  SM_ELEMENT_D(J, 3, 1) = -(kyy + ky_contact) / p.m;
  SM_ELEMENT_D(J, 3, 3) = -p.c / p.m;
  return 0;
}

class Cvode : public Baseline {
 public:
  Cvode(const Tolerances& tol, CvodeMethod method) : tol_(tol), method_(method) {
    if (SUNContext_Create(nullptr, &sun_) != 0) throw std::runtime_error("SUNContext_Create failed");
    y_ = N_VNew_Serial(4, sun_);
    atol_ = N_VNew_Serial(4, sun_);
    double* a = N_VGetArrayPointer(atol_);
    a[0] = a[1] = tol.atol_position;
    a[2] = a[3] = tol.atol_velocity;
    N_VConst(0.0, y_);
    mem_ = CVodeCreate(method == CvodeMethod::kBdfNewton ? CV_BDF : CV_ADAMS, sun_);
    Check(CVodeInit(mem_, Rhs, 0.0, y_), "CVodeInit");
    Check(CVodeSVtolerances(mem_, tol.rtol, atol_), "CVodeSVtolerances");
    Check(CVodeSetUserData(mem_, &ctx_), "CVodeSetUserData");
    Check(CVodeRootInit(mem_, Rotor::kSurfaces, Roots), "CVodeRootInit");
    Check(CVodeSetMaxNumSteps(mem_, 1000000), "CVodeSetMaxNumSteps");
    Check(CVodeSetNoInactiveRootWarn(mem_), "CVodeSetNoInactiveRootWarn");
    if (method == CvodeMethod::kAdamsFixedPoint) {
      nls_ = SUNNonlinSol_FixedPoint(y_, 0, sun_);
      Check(CVodeSetNonlinearSolver(mem_, nls_), "CVodeSetNonlinearSolver");
    } else {
      A_ = SUNDenseMatrix(4, 4, sun_);
      ls_ = SUNLinSol_Dense(y_, A_, sun_);
      Check(CVodeSetLinearSolver(mem_, ls_, A_), "CVodeSetLinearSolver");
      Check(CVodeSetJacFn(mem_, Jacobian), "CVodeSetJacFn");
    }
  }
  ~Cvode() override {
    CVodeFree(&mem_);
    if (nls_) SUNNonlinSolFree(nls_);
    if (ls_) SUNLinSolFree(ls_);
    if (A_) SUNMatDestroy(A_);
    N_VDestroy(atol_);
    N_VDestroy(y_);
    SUNContext_Free(&sun_);
  }
  std::string name() const override {
    switch (method_) {
      case CvodeMethod::kAdamsFixedPoint: return "cvode_adams";
      case CvodeMethod::kAdamsNewton: return "cvode_adams_newton";
      case CvodeMethod::kBdfNewton: return "cvode_bdf";
    }
    return "cvode";
  }

  HoldStatus Hold(const Model& model, double rpm, int settle, int measure, int spr, double u[4],
                  SynchronousRecord* record, HoldStats* stats) override {
    const Rotor r(model, rpm);
    const double period = 60.0 / rpm;
    const double t_end = (settle + measure) * period;
    const long total = static_cast<long>(measure) * spr;
    record->samples_per_rev = spr;
    record->x.assign(total, 0.0);
    record->y.assign(total, 0.0);
    record->rpm.assign(measure, rpm);
    auto sample_time = [&](long i) { return (static_cast<double>(settle) * spr + i) * period / spr; };

    ctx_.rotor = &r;
    ctx_.side = r.SideOf(u);
    ctx_.rhs = 0;
    double* y = N_VGetArrayPointer(y_);
    for (int c = 0; c < 4; ++c) y[c] = u[c];
    auto fail = [&](const char* what, int flag, double t) {
      return HoldStatus{false, name() + ": " + what + " returned " + std::to_string(flag) +
                                   " at t = " + std::to_string(t) + " s, " +
                                   std::to_string(rpm) + " rpm"};
    };
    auto restart = [&](double t) {
      int f = CVodeReInit(mem_, t, y_);
      if (f == 0) f = CVodeSetStopTime(mem_, t_end);
      if (f == 0) f = CVodeSetMaxStep(mem_, tol_.max_step_revs * period);
      return f;
    };
    if (int f = restart(0.0); f != 0) return fail("CVodeReInit", f, 0.0);
    long next = 0, events = 0, steps = 0;
    double t = 0.0;
    int found[Rotor::kSurfaces];
    while (true) {
      if (next < total && sample_time(next) <= t) {  // a sample at the start: CVode needs tout > t
        record->x[next] = y[0];
        record->y[next] = y[1];
        ++next;
        continue;
      }
      const double tout = next < total ? sample_time(next) : t_end;
      const int flag = CVode(mem_, tout, y_, &t, CV_NORMAL);
      if (flag < 0) return fail("CVode", flag, t);
      if (flag == CV_ROOT_RETURN) {
        CVodeGetRootInfo(mem_, found);
        for (int i = 0; i < Rotor::kSurfaces; ++i) {
          if (found[i] != 0 && r.Active(i, ctx_.side)) Rotor::Cross(i, found[i], &ctx_.side);
        }
        long n = 0;
        CVodeGetNumSteps(mem_, &n);
        steps += n;
        ++events;
        if (int f = restart(t); f != 0) return fail("CVodeReInit", f, t);
        continue;
      }
      if (next < total) {
        record->x[next] = y[0];
        record->y[next] = y[1];
        ++next;
      } else {
        break;
      }
    }
    long n = 0;
    CVodeGetNumSteps(mem_, &n);
    steps += n;
    for (int c = 0; c < 4; ++c) u[c] = y[c];
    stats->steps += steps;
    stats->rhs += ctx_.rhs;
    stats->events += events;
    return {};
  }

 private:
  static void Check(int flag, const char* what) {
    if (flag != 0) throw std::runtime_error(std::string(what) + " failed: " + std::to_string(flag));
  }
  Tolerances tol_;
  CvodeMethod method_;
  Context ctx_;
  SUNContext sun_ = nullptr;
  N_Vector y_ = nullptr, atol_ = nullptr;
  void* mem_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
};

}  // namespace

std::unique_ptr<Baseline> MakeCvode(const Tolerances& tol, CvodeMethod method) {
  return std::make_unique<Cvode>(tol, method);
}

}  // namespace rubid::bench
