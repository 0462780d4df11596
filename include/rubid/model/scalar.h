// Scalar helpers shared by the double and ceres::Jet paths.
#pragma once

#include <cmath>
#include <type_traits>

// On the hot kernels of the integrator (a Dormand-Prince step, the right-hand side, the Hermite
// samples): GCC otherwise leaves the Jet's 5-element Eigen loops as calls, a third of a
// Jacobian replay's time (perf, Fit/eval/jacobian). Inlining everything they call removes them.
#if defined(__GNUC__)
#define RUBID_FLATTEN __attribute__((flatten))
#else
#define RUBID_FLATTEN
#endif

// On small functions asked at every step, event test and sample (the speed profile): GCC kept
// SpeedProfile::Evaluate out of line, 9 % of a 10-rpm sweep's instructions (callgrind).
#if defined(__GNUC__)
#define RUBID_INLINE inline __attribute__((always_inline))
#else
#define RUBID_INLINE inline
#endif

namespace rubid {

// The value part of a scalar: itself for arithmetic types, .a for ceres::Jet.
template <typename T>
inline double ValueOf(const T& v) {
  if constexpr (std::is_arithmetic_v<T>) {
    return static_cast<double>(v);
  } else {
    return v.a;
  }
}

// Overwrites the value part, keeping any derivative part.
template <typename T>
inline void SetValue(T* v, double a) {
  if constexpr (std::is_arithmetic_v<T>) {
    *v = a;
  } else {
    v->a = a;
  }
}

// sin and cos of one argument; for a Jet from one sincos of the value (ceres' sin and cos each
// evaluate both), the values as ceres' own.
template <typename T>
inline void SinCos(const T& x, T* s, T* c) {
  using std::cos;
  using std::sin;
  if constexpr (std::is_arithmetic_v<T>) {
    *s = sin(x);
    *c = cos(x);
  } else {
    const double sv = std::sin(x.a), cv = std::cos(x.a);
    s->a = sv;
    s->v = cv * x.v;
    c->a = cv;
    c->v = -sv * x.v;
  }
}

}  // namespace rubid
