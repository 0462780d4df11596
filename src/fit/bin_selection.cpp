#include "rubid/fit/bin_selection.h"
#include "rubid/util/format.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "line_stats.h"
#include "rubid/util/units.h"

namespace rubid {

namespace {

bool ParseRpm(std::string_view text, double* rpm, std::string* why) {
  double w;
  if (!ParseQuantity(text, "speed", &w, why)) return false;
  *rpm = RadPerSecToRpm(w);
  return true;
}

using internal::Median;

// Speed change per revolution inside a bin (rpm per revolution, least squares over its revs).
double BinRate(const FitSweep& s, const std::vector<int>& revs) {
  std::vector<double> rpm(revs.size());
  for (size_t i = 0; i < revs.size(); ++i) {
    rpm[i] = 60.0 / (s.rev_start_s[revs[i] + 1] - s.rev_start_s[revs[i]]);
  }
  return internal::SlopePerIndex(rpm);
}

std::string TransientReason(const BinSelectionSettings& o, const FitSweep& s, size_t b) {
  const double decay = 2.0 * s.rig_m_kg / s.rig_c_kg_per_s;  // envelope time constant, s
  const double end = s.rev_start_s[s.bins[b].back() + 1] - s.rev_start_s.front();
  if (end >= o.transient_decay_times * decay) return "";
  return "start transient (ends " + FormatFixed(end, 2) + " s after the record's first mark, within " +
         FormatG(o.transient_decay_times, 4) + " decay times 2m/c = " + FormatFixed(decay, 2) + " s)";
}

// A bin's pk-pk trend per revolution, x or y.
double TrendPerRev(const FitSweep& s, size_t b, int axis) {
  const BinScatter& sc = s.scatter[b];
  const double revs = static_cast<double>(s.bins[b].size());
  return (axis == 0 ? sc.pp_trend_x : sc.pp_trend_y) / std::max(1.0, revs - 1.0);
}

std::string TrendReason(const BinSelectionSettings& o, const FitSweep& s, size_t b) {
  if (b >= s.scatter.size() || s.scatter[b].revs < 3) return "";
  const size_t nb = std::min(s.bins.size(), s.scatter.size());
  const BinScatter& sc = s.scatter[b];
  const double revs = static_cast<double>(s.bins[b].size());
  for (int axis = 0; axis < 2; ++axis) {
    // What the sweep's own slope explains: the median trend per revolution of up to two bins
    // on each side (robust to one neighbour that jumps itself).
    std::vector<double> near;
    for (size_t k = b >= 2 ? b - 2 : 0; k < nb && k <= b + 2; ++k) {
      if (k != b && s.scatter[k].revs >= 3) near.push_back(TrendPerRev(s, k, axis));
    }
    const double expected = near.empty() ? 0.0 : Median(near) * (revs - 1.0);
    const double trend = axis == 0 ? sc.pp_trend_x : sc.pp_trend_y;
    const double pp = axis == 0 ? s.measured[b].pp_x : s.measured[b].pp_y;
    const double noise = std::sqrt(2.0) * s.noise_m + (axis == 0 ? sc.pp_x : sc.pp_y);
    const double excess = std::fabs(trend - expected);
    if (excess > o.trend_sigmas * noise && excess > o.trend_fraction * pp) {
      return std::string("amplitude trend (pk-pk ") + (axis == 0 ? "x" : "y") + " changes by " +
             FormatFixed(trend * 1e6, 1) + " um across the bin, its neighbours' slope explains " +
             FormatFixed(expected * 1e6, 1) + " um)";
    }
  }
  return "";
}

std::string SpikeReason(const BinSelectionSettings& o, const FitSweep& s, size_t b) {
  if (b >= s.scatter.size() || s.scatter[b].revs < 5) return "";
  const BinScatter& sc = s.scatter[b];
  const double spread = std::max(sc.pp_spread, std::sqrt(2.0) * s.noise_m);
  if (!(spread > 0) || sc.pp_outlier <= o.spike_sigmas * spread) return "";
  const int r = s.bins[b][std::clamp(sc.outlier_rev, 0, static_cast<int>(s.bins[b].size()) - 1)];
  return "outlying revolution: a probe spike or a transient's beat (the revolution at " +
         FormatFixed(s.rev_start_s[r] - s.rev_start_s.front(), 2) + " s has pk-pk " +
         FormatFixed(sc.pp_outlier * 1e6, 1) + " um off the bin's trend)";
}

std::string SpeedReason(const BinSelectionSettings& o, const FitSweep& s, size_t b,
                        double sweep_rate) {
  if (static_cast<int>(s.bins[b].size()) < o.dwell_revs || sweep_rate == 0.0) return "";
  const double rate = BinRate(s, s.bins[b]);
  if (rate * sweep_rate < 0 && std::fabs(rate) > o.dwell_rate_fraction * std::fabs(sweep_rate)) {
    return "speed reverses (" + FormatFixed(rate, 3) + " rpm per revolution in a sweep going " +
           FormatFixed(sweep_rate, 3) + ")";
  }
  if (std::fabs(rate) < o.dwell_rate_fraction * std::fabs(sweep_rate)) {
    return "speed dwells (" + std::to_string(s.bins[b].size()) + " revolutions at " +
           FormatFixed(rate, 3) + " rpm per revolution in a sweep going " + FormatFixed(sweep_rate, 3) +
           ")";
  }
  return "";
}

// The sweep's typical rate, rpm per revolution (0 for stepped sweeps, whose bins hold).
double SweepRate(const FitSweep& s) {
  std::vector<double> rates;
  for (const std::vector<int>& revs : s.bins) rates.push_back(BinRate(s, revs));
  const double med = Median(rates);
  // Stepped sweeps: each hold is flat; the median rate is then noise about 0.
  return std::fabs(med) > 1e-3 ? med : 0.0;
}

void Join(std::string* out, const std::string& reason) {
  if (reason.empty()) return;
  if (!out->empty()) *out += "; ";
  *out += reason;
}

// Why a bin is out by the user's choice ("" if it stays).
std::string ChoiceReason(const SweepBinChoice& c, const std::string& where, double rpm,
                         double half_bin) {
  if (c.range && !c.range->Contains(rpm)) {
    return "outside speed_range " + FormatG(c.range->lo_rpm, 4) + ":" + FormatG(c.range->hi_rpm, 4) + " rpm" +
           where;
  }
  for (size_t i = 0; i < c.exclude.size(); ++i) {
    SpeedInterval e = c.exclude[i];
    if (i < c.exclude_single.size() && c.exclude_single[i]) {
      e.lo_rpm -= half_bin;
      e.hi_rpm += half_bin;
    }
    if (e.Contains(rpm)) return "excluded" + where;
  }
  return "";
}

void RemoveBins(const std::vector<std::string>& reasons, FitSweep* s) {
  std::vector<int> new_index(s->bins.size(), -1);
  FitSweep out = *s;
  out.bins.clear(), out.measured.clear(), out.scatter.clear(), out.bin_flags.clear();
  out.bin_sigma_factor.clear(), out.orbit_bins.clear(), out.measured_orbits.clear();
  for (size_t b = 0; b < s->bins.size(); ++b) {
    if (!reasons[b].empty()) {
      out.left_out.push_back({s->measured[b].speed_rpm, s->bins[b].front(),
                              static_cast<int>(s->bins[b].size()), reasons[b]});
      continue;
    }
    new_index[b] = static_cast<int>(out.bins.size());
    out.bins.push_back(s->bins[b]);
    out.measured.push_back(s->measured[b]);
    if (b < s->scatter.size()) out.scatter.push_back(s->scatter[b]);
    if (b < s->bin_flags.size()) out.bin_flags.push_back(s->bin_flags[b]);
    if (b < s->bin_sigma_factor.size()) out.bin_sigma_factor.push_back(s->bin_sigma_factor[b]);
  }
  for (size_t i = 0; i < s->orbit_bins.size(); ++i) {
    const int nb = new_index[s->orbit_bins[i]];
    if (nb < 0) continue;
    out.orbit_bins.push_back(nb);
    if (i < s->measured_orbits.size()) out.measured_orbits.push_back(s->measured_orbits[i]);
  }
  *s = std::move(out);
}

}  // namespace

bool ParseSpeedInterval(std::string_view text, SpeedInterval* out, bool* single,
                        std::string* why) {
  const size_t colon = text.find(':');
  *single = colon == std::string_view::npos;
  std::string w;
  if (*single) {
    if (!ParseRpm(text, &out->lo_rpm, &w)) return *why = w, false;  // w quotes the text
    out->hi_rpm = out->lo_rpm;
    return true;
  }
  if (!ParseRpm(text.substr(0, colon), &out->lo_rpm, &w) ||
      !ParseRpm(text.substr(colon + 1), &out->hi_rpm, &w)) {
    *why = w + " (expected LO:HI in rpm, e.g. 1200:2000)";
    return false;
  }
  if (!(out->lo_rpm <= out->hi_rpm)) {
    *why = "'" + std::string(text) + "': the lower speed exceeds the upper";
    return false;
  }
  return true;
}

std::string_view NonStationaryName(NonStationary n) {
  switch (n) {
    case NonStationary::kKeep: return "keep";
    case NonStationary::kDownweight: return "downweight";
    case NonStationary::kExclude: return "exclude";
  }
  return "keep";
}

bool ParseNonStationary(std::string_view text, NonStationary* n) {
  for (NonStationary v : {NonStationary::kKeep, NonStationary::kDownweight, NonStationary::kExclude}) {
    if (text == NonStationaryName(v)) return *n = v, true;
  }
  return false;
}

bool BinSelectionSettings::IsValid(std::string* why) const {
  auto bad = [&](const std::string& m) { return *why = "bins." + m, false; };
  if (!(downweight_sigma >= 1.0)) return bad("downweight_sigma must be >= 1");
  if (!(transient_decay_times >= 0.0)) return bad("transient_decay_times must be >= 0");
  if (!(trend_sigmas > 0.0) || !(trend_fraction >= 0.0)) return bad("trend_sigmas must be > 0, trend_fraction >= 0");
  if (!(spike_sigmas > 0.0)) return bad("spike_sigmas must be > 0");
  if (!(dwell_rate_fraction >= 0.0 && dwell_rate_fraction < 1.0)) return bad("dwell_rate_fraction must be in [0, 1)");
  if (dwell_revs < 3) return bad("dwell_revs must be >= 3");
  return true;
}

std::vector<std::string> NonStationaryReasons(const BinSelectionSettings& o, const FitSweep& s) {
  std::vector<std::string> out(s.bins.size());
  const double rate = SweepRate(s);
  for (size_t b = 0; b < s.bins.size(); ++b) {
    Join(&out[b], TransientReason(o, s, b));
    Join(&out[b], SpeedReason(o, s, b, rate));
    Join(&out[b], TrendReason(o, s, b));
    Join(&out[b], SpikeReason(o, s, b));
  }
  return out;
}

bool SelectBins(const BinSelectionSettings& o, FitSweep* s, std::string* why) {
  const size_t nb = s->bins.size();
  const auto it = o.per_sweep.find(s->name);
  std::vector<std::string> out(nb);
  for (size_t b = 0; b < nb; ++b) {
    const double rpm = s->measured[b].speed_rpm, half = 0.5 * s->bin_rpm;
    out[b] = ChoiceReason(o.all, "", rpm, half);
    if (out[b].empty() && it != o.per_sweep.end()) {
      out[b] = ChoiceReason(it->second, " (for this sweep)", rpm, half);
    }
  }
  s->bin_flags = NonStationaryReasons(o, *s);
  s->bin_sigma_factor.assign(nb, 1.0);
  for (size_t b = 0; b < nb; ++b) {
    if (s->bin_flags[b].empty() || o.non_stationary == NonStationary::kKeep) continue;
    if (o.non_stationary == NonStationary::kExclude) {
      if (out[b].empty()) out[b] = "not stationary: " + s->bin_flags[b];
    } else {
      s->bin_sigma_factor[b] = o.downweight_sigma;
    }
  }
  RemoveBins(out, s);
  if (s->bins.empty()) {
    *why = "sweep '" + s->name + "': no speed bin left after the bin selection (speed_range, " +
           "exclude, non_stationary = \"" + std::string(NonStationaryName(o.non_stationary)) +
           "\")";
    return false;
  }
  return true;
}

}  // namespace rubid
