#include "rubid/features/full_spectrum.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_fft_complex.h>

#include <cmath>
#include <stdexcept>

namespace rubid {

bool FullSpectrumOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = "FullSpectrumOptions." + m;
    return false;
  };
  if (orders_per_x < 1 || orders_per_x > 48) return fail("orders_per_x must be in [1, 48]");
  if (!(max_order > 0 && max_order <= 64)) return fail("max_order must be in (0, 64] X");
  if (max_order * orders_per_x < 1) return fail("max_order * orders_per_x must be >= 1 (no orders)");
  return true;
}

std::vector<double> FullSpectrumOrders(const FullSpectrumOptions& options) {
  const int k_max = static_cast<int>(std::floor(options.max_order * options.orders_per_x + 1e-9));
  std::vector<double> orders;
  for (int k = -k_max; k <= k_max; ++k) {
    if (k != 0) orders.push_back(static_cast<double>(k) / options.orders_per_x);
  }
  return orders;
}

FullSpectrum ComputeFullSpectrum(const SynchronousRecord& record, const FullSpectrumOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  features_internal::CheckRecord(record.samples_per_rev, record.x.size(), record.y.size(), record.rpm.size());
  const int S = record.samples_per_rev, revs = record.revs();
  const int n = options.orders_per_x;
  const int N = revs >= n ? revs / n * n : revs;  // the last whole multiple of n revolutions
  const std::size_t first = static_cast<std::size_t>(revs - N) * S, M = static_cast<std::size_t>(N) * S;

  FullSpectrum out;
  out.n_revs = N;
  for (int r = revs - N; r < revs; ++r) out.speed_rpm += record.rpm[r] / N;
  out.order = FullSpectrumOrders(options);
  out.amp_pp.assign(out.order.size(), std::nan(""));
  out.phase_deg.assign(out.order.size(), std::nan(""));

  // z = x + i y, interleaved as GSL's packed complex array; its forward transform is
  // sum_j z_j exp(-2 pi i b j / M), so order q sits at bin q N (forward) and M - q N (reverse).
  std::vector<double> z(2 * M);
  for (std::size_t j = 0; j < M; ++j) {
    z[2 * j] = record.x[first + j];
    z[2 * j + 1] = record.y[first + j];
  }
  gsl_fft_complex_wavetable* table = gsl_fft_complex_wavetable_alloc(M);
  gsl_fft_complex_workspace* work = gsl_fft_complex_workspace_alloc(M);
  const int status = table && work ? gsl_fft_complex_forward(z.data(), 1, M, table, work) : GSL_ENOMEM;
  gsl_fft_complex_workspace_free(work);
  gsl_fft_complex_wavetable_free(table);
  if (status != GSL_SUCCESS) throw std::runtime_error(std::string("full spectrum FFT: ") + gsl_strerror(status));

  for (std::size_t i = 0; i < out.order.size(); ++i) {
    const double bin = out.order[i] * N;  // signed DFT bin of the order
    const long b = std::lround(bin);
    if (std::abs(bin - b) > 1e-9 || std::abs(out.order[i]) >= 0.5 * S) continue;
    const std::size_t k = static_cast<std::size_t>(b >= 0 ? b : static_cast<long>(M) + b);
    const double re = z[2 * k] / M, im = z[2 * k + 1] / M;
    out.amp_pp[i] = 2.0 * std::hypot(re, im);
    out.phase_deg[i] = std::atan2(im, re) * 180.0 / M_PI;
  }
  return out;
}

}  // namespace rubid
