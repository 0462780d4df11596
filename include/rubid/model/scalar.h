// Scalar helpers shared by the double and ceres::Jet paths.
#pragma once

#include <type_traits>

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

}  // namespace rubid
