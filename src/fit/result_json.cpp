// The writer of result.json (docs/result-schema.md).
#include "rubid/fit/result_json.h"

#include "result_json_internal.h"
#include "rubid/fit/output.h"
#include "rubid/util/atomic_write.h"

#include <cmath>
#include <filesystem>

#include "rubid/measurements/sweep.h"
#include "rubid/util/units.h"
#include "rubid/version.h"
#include "rubid/features/feature_table.h"

namespace rubid {
namespace {

using json = result_internal::json;

json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// The store's reduced-table columns (measurements/sweep.h); all null when the bins are missing.
json Curves(const std::vector<Features>& bins, size_t n_bins) {
  json o = json::object();
  for (const ReducedColumn& c : MakeReducedTable(bins).columns) {
    if (bins.size() == n_bins) {
      json a = json::array();
      for (double v : c.values) a.push_back(Number(v));
      o[c.name] = a;
    } else {
      o[c.name] = json(std::vector<std::nullptr_t>(n_bins, nullptr));
    }
  }
  return o;
}

json OrbitJson(const std::string& sweep, int bin, const SynchronousRecord& r) {
  json o;
  o["sweep"] = sweep;
  o["bin"] = bin;
  double rpm = 0.0;
  for (double v : r.rpm) rpm += v / r.rpm.size();
  o["speed_rpm"] = rpm;
  o["revolutions"] = r.revs();
  json x = json::array(), y = json::array();
  for (double v : r.x) x.push_back(v * 1e6);
  for (double v : r.y) y.push_back(v * 1e6);
  o["x_um"] = x;
  o["y_um"] = y;
  return o;
}

json SettingsObject(const FitConfig& c) {
  json s;
  s["config"] = c.source;
  s["data"] = c.data;
  s["sweeps"] = c.sweeps;
  s["heldout"] = c.heldout;
  json laws = json::array();
  for (ContactLaw l : c.laws) laws.push_back(std::string(LawName(l)));
  s["laws"] = laws;
  s["free"] = c.free;
  json params = json::object();
  for (const std::string& name : ParameterNames()) {
    const ParameterSetting& p = c.parameters.at(name);
    json q;
    q["value"] = p.value ? json(*p.value) : json("from the files");
    q["lower"] = p.lower;
    q["upper"] = p.upper;
    double offset;
    q["scale"] = ParameterIsLog(name, &offset) ? "log" : "linear";
    if (offset > 0) q["log_offset"] = offset;
    q["unit"] = std::string(ParameterUnit(name));
    params[name] = q;
  }
  s["parameters"] = params;
  s["rebound_friction"] = c.rebound_friction;
  json features = json::object();
  for (const FeatureSetting& f : c.features) {
    const bool phase = f.name.rfind("phase", 0) == 0;
    json q;
    q["weight"] = f.weight;
    q["sigma"] = f.sigma_auto ? json("auto") : json(phase ? f.sigma : f.sigma * 1e6);
    q["floor"] = phase ? f.floor : f.floor * 1e6;
    q["unit"] = phase ? "deg" : "um";
    features[f.name] = q;
  }
  s["features"] = features;
  s["loss"] = std::string(LossName(c.loss));
  s["loss_per"] = "bin";
  s["non_stationary"] = std::string(NonStationaryName(c.bins.non_stationary));
  s["downweight_sigma"] = c.bins.downweight_sigma;
  s["loss_scale"] = c.loss_scale;
  s["starts"] = c.starts;
  s["threads"] = c.threads;
  s["screen_points"] = c.screen_points;
  s["derivatives"] = std::string(DerivativesName(c.derivatives));
  s["noise_bias"] = c.noise_bias;
  s["noise_bias_draws"] = c.noise_bias_draws;
  s["replay_spread_draws"] = c.replay_spread_draws;
  s["replay_spread_perturbation"] = c.replay_spread_perturbation;
  s["irregular_scatter"] = c.irregular_scatter;
  s["orbit_revs"] = c.orbit_revs;
  const IntegratorOptions& io = c.forward.integrator;
  s["simulation"] = {{"start_state", c.forward.start == StartState::kLinear     ? "linear"
                                     : c.forward.start == StartState::kMeasured ? "measured"
                                                                                : "rest"},
                     {"settle_revs", c.forward.settle_revs},
                     {"samples_per_rev", c.forward.samples_per_rev},
                     {"rtol", io.rtol},
                     {"atol_position", io.atol_position},
                     {"atol_velocity", io.atol_velocity},
                     {"max_step_revs", io.max_step_revs},
                     {"max_steps_per_rev", io.max_steps_per_rev},
                     {"max_events_per_rev", io.max_events_per_rev},
                     {"closed_form", io.closed_form},
                     {"marks", std::string(MarkSourceName(c.forward.marks))},
                     {"smooth_marks_revs", c.forward.smooth_marks_revs},
                     {"sensitivity_limit", c.forward.sensitivity_limit},
                     {"shooting", std::string(ShootingName(c.forward.shooting))},
                     {"shooting_lead_revs", c.forward.shooting_lead_revs},
                     {"shooting_tolerance", c.forward.shooting_tolerance}};
  s["binning"] = {{"speed_smoothing_revs", c.speed_smoothing_revs},
                  {"min_revs_per_bin", c.min_revs_per_bin}};
  const SolverSettings& v = c.solver;
  s["solver"] = {{"max_iterations", v.max_iterations},
                 {"start_iterations", v.start_iterations},
                 {"contact_scan_points", v.contact_scan_points},
                 {"contact_scan_margin", v.contact_scan_margin},
                 {"contact_scan_restarts", v.contact_scan_restarts},
                 {"rescue_points", v.rescue_points},
                 {"rescue_starts", v.rescue_starts},
                 {"rescue_iterations", v.rescue_iterations},
                 {"cross_law_ratio", v.cross_law_ratio},
                 {"function_tolerance", v.function_tolerance},
                 {"gradient_tolerance", v.gradient_tolerance},
                 {"parameter_tolerance", v.parameter_tolerance},
                 {"initial_trust_region_radius", v.initial_trust_region_radius},
                 {"bounds_line_search", v.bounds_line_search}};
  const UncertaintySettings& u = c.uncertainty;
  s["uncertainty"] = {{"scale_by_residual", u.scale_by_residual},
                      {"max_rms", u.max_rms},
                      {"max_relative_stderr", u.max_relative_stderr},
                      {"null_space_tolerance", u.null_space_tolerance},
                      {"null_space_share", u.null_space_share},
                      {"bound_tolerance", u.bound_tolerance},
                      {"profile", u.profile},
                      {"profile_threshold", u.profile_threshold},
                      {"profile_max_steps", u.profile_max_steps},
                      {"profile_max_iterations", u.profile_max_iterations},
                      {"profile_refine", u.profile_refine},
                      {"profile_restarts", u.profile_restarts},
                      {"profile_scan", u.profile_scan},
                      {"profile_local_scan", u.profile_local_scan},
                      {"profile_local_span", u.profile_local_span},
                      {"profile_own_spread", u.profile_own_spread}};
  return s;
}

json StartJson(const StartOutcome& o, const std::vector<std::string>& names) {
  json s;
  s["index"] = o.index;
  s["status"] = o.failed ? "failed" : (o.converged ? "converged" : "not converged");
  s["converged"] = o.converged;
  s["failed"] = o.failed;
  json ini = json::object(), fin = json::object();
  for (size_t i = 0; i < names.size() && i < o.initial.size(); ++i) ini[names[i]] = o.initial[i];
  for (size_t i = 0; i < names.size() && i < o.final.size(); ++i) fin[names[i]] = o.final[i];
  s["initial"] = ini;
  s["final"] = fin;
  s["initial_cost"] = o.initial_cost >= 0 ? json(o.initial_cost) : json(nullptr);
  s["screen_rank"] = o.screen_rank >= 0 ? json(o.screen_rank) : json(nullptr);
  s["cost"] = !o.failed && o.cost >= 0 ? json(o.cost) : json(nullptr);
  s["iterations"] = o.iterations;
  s["time_s"] = o.time_s;
  s["termination"] = o.termination;
  s["message"] = o.message;
  s["failed_evaluations"] = o.failed_evaluations;
  return s;
}

const FitSweep* FindSweep(const FitRun& run, const std::string& name) {
  for (const auto* list : {&run.fitted, &run.heldout}) {
    for (const FitSweep& s : *list) {
      if (s.name == name) return &s;
    }
  }
  return nullptr;
}

// A profile-likelihood interval (docs/result-schema.md): an end that was not found is null.
json ProfileJson(const ParameterProfile& p) {
  json j;
  j["ok"] = p.ok;
  j["ci95"] = json::array({p.ok && p.lower_found ? json(p.lower) : json(nullptr),
                           p.ok && p.upper_found ? json(p.upper) : json(nullptr)});
  j["threshold"] = p.threshold;
  j["scale"] = p.scale;
  j["estimate"] = p.estimate;
  j["lower_cost_found"] = p.lower_cost_found;
  j["rugged"] = p.rugged;
  j["best_value"] = p.ok ? json(p.best_value) : json(nullptr);
  j["message"] = p.message;
  json pts = json::array();
  for (const ProfilePoint& q : p.points) {
    pts.push_back({{"value", q.value}, {"cost", q.cost},
                   {"neg_log_likelihood", q.neg_log_likelihood}, {"delta_chi2", Number(q.delta_chi2)},
                   {"converged", q.converged}, {"iterations", q.iterations}});
  }
  j["points"] = pts;
  j["wall_s"] = p.wall_s;
  return j;
}

json ModelJson(const FitRun& run, const LawFit& f) {
  json m;
  m["law"] = std::string(LawName(f.law));
  m["fitted"] = f.ok;
  m["message"] = f.message;
  json params = json::object();
  for (const ParameterEstimate& p : f.parameters) {
    json q;
    q["value"] = p.value;
    q["stderr"] = p.std_error >= 0 ? json(p.std_error) : json(nullptr);
    q["ci95"] = p.std_error >= 0 ? json::array({p.ci_lower, p.ci_upper}) : json(nullptr);
    q["ci95_clipped"] = p.std_error >= 0 && p.ci_clipped;
    q["unit"] = p.unit;
    q["free"] = p.free;
    q["identifiable"] = p.identifiable;
    q["reason"] = p.reason;
    if (p.free) {
      q["bounds"] = json::array({p.lower, p.upper});
      q["scale"] = p.log_scale ? "log" : "linear";
    }
    if (const ParameterProfile* pr = f.FindProfile(p.name)) q["profile"] = ProfileJson(*pr);
    params[p.name] = q;
  }
  m["parameters"] = params;
  m["cost"] = f.ok ? json(f.cost) : json(nullptr);
  m["rms"] = f.ok ? Number(f.rms) : json(nullptr);
  m["model_error_penalty"] = f.ok ? Number(f.model_error_penalty) : json(nullptr);
  m["heldout_rms"] = f.ok && !(f.heldout_rms < 0) ? Number(f.heldout_rms) : json(nullptr);
  m["n_residuals"] = f.n_residuals;
  m["heldout_n_residuals"] = f.heldout_n_residuals;
  m["n_parameters"] = f.n_parameters;
  m["converged"] = f.converged;
  m["best_start"] = f.best_start;
  json starts = json::array();
  for (const StartOutcome& o : f.starts) starts.push_back(StartJson(o, f.free_names));
  m["starts"] = starts;
  m["polish"] = f.polished ? StartJson(f.polish, f.free_names) : json(nullptr);
  m["shooting_kept"] = f.shooting_kept;
  // A rejected shooting polish (shooting = "polish" fallen back to the continuous replay).
  m["shot_polish"] = f.shot_polish.index == -1 ? StartJson(f.shot_polish, f.free_names) : json(nullptr);
  m["profile_restarts"] = json::array();
  for (const StartOutcome& o : f.profile_restarts) m["profile_restarts"].push_back(StartJson(o, f.free_names));
  m["scan_restarts"] = json::array();
  for (const StartOutcome& o : f.scan_restarts) m["scan_restarts"].push_back(StartJson(o, f.free_names));
  m["rescue_restarts"] = json::array();
  for (const StartOutcome& o : f.rescue_restarts) m["rescue_restarts"].push_back(StartJson(o, f.free_names));
  m["cross_law_restarts"] = json::array();
  for (const StartOutcome& o : f.cross_law_restarts) m["cross_law_restarts"].push_back(StartJson(o, f.free_names));
  m["covariance"] = {{"ok", f.covariance_ok},
                     {"scale", f.covariance_scale},
                     {"message", f.covariance_message}};
  json corr = json::array();
  for (const auto& row : f.correlation) {
    json r = json::array();
    for (double v : row) r.push_back(Number(v));
    corr.push_back(r);
  }
  m["correlation"] = f.correlation.empty() ? json(nullptr)
                                           : json{{"names", f.free_names}, {"matrix", corr}};
  m["singular_values"] = f.singular_values;
  json curves = json::array(), orbits = json::array(), sweeps = json::array();
  for (const SweepFit& sf : f.sweeps) {
    const FitSweep* data = FindSweep(run, sf.name);
    const size_t nb = data ? data->bins.size() : sf.fitted.size();
    json c = Curves(sf.ok ? sf.fitted : std::vector<Features>{}, nb);
    json cc;
    cc["sweep"] = sf.name;
    cc["heldout"] = sf.heldout;
    for (auto it = c.begin(); it != c.end(); ++it) cc[it.key()] = it.value();
    curves.push_back(cc);
    if (sf.ok && data) {
      for (int b : data->orbit_bins) {
        if (b < static_cast<int>(sf.orbits.size())) orbits.push_back(OrbitJson(sf.name, b, sf.orbits[b]));
      }
    }
    json s;
    s["name"] = sf.name;
    s["heldout"] = sf.heldout;
    s["ok"] = sf.ok;
    s["message"] = sf.message;
    s["rms"] = sf.ok ? json(sf.rms) : json(nullptr);
    s["n_residuals"] = sf.residuals.size();
    json frms = json::object();
    for (size_t i = 0; i < sf.feature_rms.size() && i < run.config.features.size(); ++i) {
      FeatureId id;
      FindFeature(run.config.features[i].name, &id);
      frms[FeatureColumn(id)] = sf.feature_rms[i];
    }
    s["feature_rms"] = frms;
    // The weighted residual (in sigma) of each bin and feature, for the rank stage's misfit
    // analysis (docs/ranking.md, "Where the misfit sits").
    json res = json::object();
    const size_t nf = run.config.features.size();
    for (size_t i = 0; sf.ok && nf > 0 && i < nf; ++i) {
      FeatureId id;
      FindFeature(run.config.features[i].name, &id);
      json a = json::array();
      for (size_t b = 0; (b + 1) * nf <= sf.residuals.size(); ++b) a.push_back(Number(sf.residuals[b * nf + i]));
      res[FeatureColumn(id)] = a;
    }
    s["residuals"] = sf.ok ? res : json(nullptr);
    s["derivatives_dropped_bins"] = sf.derivatives_dropped_bins;
    s["irregular_bins"] = sf.irregular_bins;
    s["model_error_bins"] = sf.model_error_bins;
    sweeps.push_back(s);
  }
  m["curves"] = curves;
  m["orbits"] = orbits;
  m["sweeps"] = sweeps;
  const FitTiming& t = f.timing;
  m["timing"] = {{"wall_s", t.wall_s},
                 {"residual_evaluations", t.residual_evaluations},
                 {"jacobian_evaluations", t.jacobian_evaluations},
                 {"failed_evaluations", t.failed_evaluations},
                 {"dropped_bins", t.dropped_bins},
                 {"residual_eval_s", t.residual_s},
                 {"jacobian_eval_s", t.jacobian_s},
                 {"screen_evaluations", t.screen_evaluations},
                 {"screen_s", t.screen_s}};
  return m;
}

// Which bins the fit down-weighted (not stationary) and which it left out, with the reasons.
json BinSelectionJson(const FitSweep& s) {
  json flagged = json::array(), left = json::array();
  for (size_t b = 0; b < s.bin_flags.size() && b < s.measured.size(); ++b) {
    if (s.bin_flags[b].empty()) continue;
    const double factor = b < s.bin_sigma_factor.size() ? s.bin_sigma_factor[b] : 1.0;
    flagged.push_back({{"bin", b},
                       {"speed_rpm", s.measured[b].speed_rpm},
                       {"reason", s.bin_flags[b]},
                       {"sigma_factor", factor},
                       {"action", factor > 1.0 ? "downweighted" : "kept"}});
  }
  for (const FitSweep::LeftOutBin& l : s.left_out) {
    left.push_back({{"speed_rpm", l.speed_rpm},
                    {"first_rev", l.first_rev},
                    {"revs", l.revs},
                    {"reason", l.reason}});
  }
  return {{"flagged", flagged}, {"left_out", left}};
}

json SweepJson(const FitSweep& s, bool heldout) {
  json j;
  j["name"] = s.name;
  j["file"] = s.file;
  j["direction"] = std::string(DirectionName(s));
  j["synthetic"] = s.synthetic;
  j["heldout"] = heldout;
  j["clearance_m"] = s.clearance_m;
  j["noise_m"] = s.noise_m > 0 ? json(s.noise_m) : json(nullptr);
  if (s.initial_state) {
    const InitialState& st = *s.initial_state;
    j["initial_state"] = {{"t_s", st.t_s},
                          {"method", st.periodic ? "periodic" : "local"},
                          {"x_um", st.x_m * 1e6},
                          {"y_um", st.y_m * 1e6},
                          {"vx_mm_per_s", st.vx_m_per_s * 1e3},
                          {"vy_mm_per_s", st.vy_m_per_s * 1e3},
                          {"sigma_position_um", st.sigma_position_m * 1e6},
                          {"sigma_velocity_mm_per_s", st.sigma_velocity_m_per_s * 1e3}};
  } else {
    j["initial_state"] = nullptr;
  }
  j["n_bins"] = s.bins.size();
  double lo = 1e300, hi = -1e300;
  for (const Features& f : s.measured) {
    lo = std::min(lo, f.speed_rpm);
    hi = std::max(hi, f.speed_rpm);
  }
  j["speed_min_rpm"] = lo;
  j["speed_max_rpm"] = hi;
  j["revolutions"] = s.revolutions();
  j["rig"] = {{"m_kg", s.rig_m_kg}, {"c_kg_per_s", s.rig_c_kg_per_s}, {"k_N_per_m", s.rig_k_N_per_m}};
  j["measured"] = Curves(s.measured, s.bins.size());
  json orbits = json::array();
  for (size_t i = 0; i < s.measured_orbits.size() && i < s.orbit_bins.size(); ++i) {
    if (s.measured_orbits[i].revs() > 0) orbits.push_back(OrbitJson(s.name, s.orbit_bins[i], s.measured_orbits[i]));
  }
  j["orbits"] = orbits;
  j["bin_selection"] = BinSelectionJson(s);
  return j;
}

}  // namespace

std::string SettingsJson(const FitConfig& config) { return SettingsObject(config).dump(2); }

namespace result_internal {

json ResultDocument(const FitRun& run) {
  json r;
  r["format"] = "rubid-fit-result";
  r["format_version"] = 1;
  r["version"] = RUBID_VERSION;
  r["rubid_version"] = RUBID_VERSION;
  r["settings"] = SettingsObject(run.config);
  json data = json::array();
  for (const std::string& file : run.data_files) {
    json d;
    d["file"] = file;
    json names = json::array();
    for (const auto* list : {&run.fitted, &run.heldout}) {
      for (const FitSweep& s : *list) {
        if (s.file == file) names.push_back(s.name);
      }
    }
    d["sweeps"] = names;
    data.push_back(d);
  }
  r["data"] = data;
  json sweeps = json::array();
  for (const FitSweep& s : run.fitted) sweeps.push_back(SweepJson(s, false));
  for (const FitSweep& s : run.heldout) sweeps.push_back(SweepJson(s, true));
  r["sweeps"] = sweeps;
  json models = json::array();
  for (const LawFit& f : run.laws) models.push_back(ModelJson(run, f));
  r["models"] = models;
  r["wall_s"] = run.wall_s;
  return r;
}

}  // namespace result_internal

std::string ResultJson(const FitRun& run) { return result_internal::ResultDocument(run).dump(1); }

bool WriteResultJson(const std::string& path, const FitRun& run, std::string* error) {
  return WriteFileAtomic(path, ResultJson(run) + "\n", error);
}

}  // namespace rubid
