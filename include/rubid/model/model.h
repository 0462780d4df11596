// The rubbing Jeffcott rotor: rig, unbalance, bearing clearance and contact law.
// SI units throughout; displacements are measured from the rest position.
#pragma once

#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace rubid {

// The contact laws rubid knows. Each has its own file in include/rubid/model/contact/.
enum class ContactLaw {
  kPiecewiseLinear,  // Eq. (3): N = Kc (y - d) for y > d, friction mu N.
  kRebound,          // Eq. (4): impact y' -> -nu y', optional friction impulse, sticking.
  kHuntCrossley,     // Hertzian N = Kh δ^1.5 (1 + 1.5 α δ'), friction mu N (not in the paper).
  kKelvinVoigt,      // N = max(0, Kc δ + Cc δ'), friction mu N (not in the paper; ROSS's rub law).
};

std::string_view LawName(ContactLaw law);  // "piecewise", "rebound", "hunt-crossley", "kelvin-voigt"
// Parses "piecewise" (or "piecewise-linear"), "rebound", "hunt-crossley" (or "hc"),
// "kelvin-voigt" (or "kv").
// Returns false for an unknown name.
bool ParseLaw(std::string_view name, ContactLaw* law);

// Model parameters, templated on the scalar so that a fit can carry ceres::Jet derivatives.
// The rig defaults are Table 1 of the paper; the contact defaults its best fit (Kc = 2000 k, mu = 0.1).
template <typename T>
struct ModelT {
  ContactLaw law = ContactLaw::kPiecewiseLinear;
  T m = T(1.25);        // rotor mass, kg (Table 1)
  T c = T(8.5);         // viscous damping, kg/s (Table 1)
  T k = T(35000.0);     // shaft stiffness, N/m (Table 1: 35 N/mm)
  T e = T(36e-6);       // unbalance eccentricity, m (Table 1: 0.036 mm)
  T beta = T(0.0);      // heavy-spot angle from the keyphasor mark, in the direction of rotation, rad
  T db = T(0.0);        // bearing clearance (radial dead band of the shaft force), m; 0 = linear shaft
  T d = T(1e-4);        // clearance to the protrusion in +y, m
  T Rs = T(5e-3);       // shaft radius at the contact (slip velocity x' - omega Rs), m (RK-4: 5 mm)
  T Kc = T(7.0e7);      // piecewise-linear and Kelvin-Voigt contact stiffness, N/m (2000 k)
  T Cc = T(1500.0);     // Kelvin-Voigt contact damping, N s/m (0.08 of critical 2 sqrt(Kc m))
  T mu = T(0.1);        // Coulomb friction coefficient, -
  T nu = T(0.1);        // rebound coefficient of restitution, - in [0, 1]
  T Kh = T(7.0e10);     // Hunt-Crossley Hertzian stiffness, N/m^1.5 (Kh sqrt(1 um) = 2000 k)
  T hc_alpha = T(0.5);  // Hunt-Crossley damping factor, s/m (restitution ~ 1 - alpha v_impact)
  T W = T(0.0);         // static load on the rotor (gravity on a horizontal rig), N; 0 = none
  T W_angle = T(0.0);   // its direction from +x toward +y, rad (-pi/2: toward -y)
  bool rebound_friction = false;  // rebound: apply the friction impulse -mu (1 + nu) |y'-| sign(slip)
  double stick_velocity = 1e-5;   // rebound: an impact slower than this (m/s) sticks to the stop

  // Checks every parameter; on failure names it, its value and the allowed range.
  bool IsValid(std::string* why) const;
};

using Model = ModelT<double>;

// Whether the static load W acts: a non-zero value, or (Jet) a derivative to carry at W = 0.
template <typename T>
inline bool HasStaticLoad(const ModelT<T>& p) {
  if constexpr (std::is_arithmetic_v<T>) {
    return p.W != 0.0;
  } else {
    return p.W.a != 0.0 || !p.W.v.isZero();
  }
}

// Names a user can set: m, c, k, e, beta, db, d, Rs, Kc, mu, nu, Kh, hc_alpha, Cc, W, W_angle.
const std::vector<std::string>& ParameterNames();
// Whether a parameter acts in the given law (e, beta, db, d, m, c, k, Rs, W, W_angle act in all).
bool LawHasParameter(ContactLaw law, std::string_view name);
// The SI unit of a parameter, e.g. "m", "N/m", "rad", "-".
std::string_view ParameterUnit(std::string_view name);

// Pointer to the named member, or nullptr for an unknown name.
template <typename T>
T* FindParameter(ModelT<T>& model, std::string_view name) {
  if (name == "m") return &model.m;
  if (name == "c") return &model.c;
  if (name == "k") return &model.k;
  if (name == "e") return &model.e;
  if (name == "beta") return &model.beta;
  if (name == "db") return &model.db;
  if (name == "d") return &model.d;
  if (name == "Rs") return &model.Rs;
  if (name == "Kc") return &model.Kc;
  if (name == "mu") return &model.mu;
  if (name == "nu") return &model.nu;
  if (name == "Kh") return &model.Kh;
  if (name == "hc_alpha") return &model.hc_alpha;
  if (name == "Cc") return &model.Cc;
  if (name == "W") return &model.W;
  if (name == "W_angle") return &model.W_angle;
  return nullptr;
}

// Converts a model between scalar types (double -> Jet with zero derivatives, and back).
template <typename To, typename From, typename Convert>
ModelT<To> CastModel(const ModelT<From>& in, Convert conv) {
  ModelT<To> out;
  out.law = in.law;
  out.m = conv(in.m); out.c = conv(in.c); out.k = conv(in.k); out.e = conv(in.e);
  out.beta = conv(in.beta); out.db = conv(in.db); out.d = conv(in.d); out.Rs = conv(in.Rs);
  out.Kc = conv(in.Kc); out.mu = conv(in.mu); out.nu = conv(in.nu); out.Kh = conv(in.Kh);
  out.hc_alpha = conv(in.hc_alpha);
  out.Cc = conv(in.Cc); out.W = conv(in.W); out.W_angle = conv(in.W_angle);
  out.rebound_friction = in.rebound_friction;
  out.stick_velocity = in.stick_velocity;
  return out;
}

// Linear (no contact, no dead band) natural frequency sqrt(k/m), rad/s.
double NaturalFrequency(const Model& model);
// Critical speed of the linear rotor, rpm.
double CriticalSpeedRpm(const Model& model);

}  // namespace rubid
