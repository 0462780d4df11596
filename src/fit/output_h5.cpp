#include <hdf5.h>

#include <cmath>
#include <filesystem>

#include "rubid/util/hdf5_lock.h"
#include "rubid/util/atomic_write.h"
#include "rubid/fit/output.h"
#include "rubid/measurements/sweep.h"
#include "rubid/version.h"
#include "rubid/features/feature_table.h"

namespace rubid {
namespace {

struct H5Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

hid_t Check(hid_t id, const std::string& what) {
  if (id < 0) throw H5Error(what);
  return id;
}

// Closes an HDF5 object of any kind when it goes out of scope.
struct Closer {
  hid_t id;
  ~Closer() {
    if (id < 0) return;
    switch (H5Iget_type(id)) {
      case H5I_FILE: H5Fclose(id); break;
      case H5I_GROUP: H5Gclose(id); break;
      case H5I_DATASET: H5Dclose(id); break;
      case H5I_DATASPACE: H5Sclose(id); break;
      case H5I_DATATYPE: H5Tclose(id); break;
      case H5I_ATTR: H5Aclose(id); break;
      default: break;
    }
  }
};

hid_t Group(hid_t parent, const std::string& name) {
  return Check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
               "create group " + name);
}

void Attr(hid_t obj, const std::string& name, double v) {
  Closer space{Check(H5Screate(H5S_SCALAR), "dataspace")};
  Closer a{Check(H5Acreate2(obj, name.c_str(), H5T_NATIVE_DOUBLE, space.id, H5P_DEFAULT, H5P_DEFAULT),
                 "attribute " + name)};
  Check(H5Awrite(a.id, H5T_NATIVE_DOUBLE, &v), "write attribute " + name);
}

void Attr(hid_t obj, const std::string& name, const std::string& v) {
  Closer type{Check(H5Tcopy(H5T_C_S1), "string type")};
  H5Tset_size(type.id, std::max<size_t>(1, v.size()));
  H5Tset_cset(type.id, H5T_CSET_UTF8);
  Closer space{Check(H5Screate(H5S_SCALAR), "dataspace")};
  Closer a{Check(H5Acreate2(obj, name.c_str(), type.id, space.id, H5P_DEFAULT, H5P_DEFAULT),
                 "attribute " + name)};
  const std::string s = v.empty() ? std::string(1, '\0') : v;
  Check(H5Awrite(a.id, type.id, s.data()), "write attribute " + name);
}

// A 1-D (cols = 0) or 2-D (rows x cols) dataset of doubles.
void Dataset(hid_t parent, const std::string& name, const std::vector<double>& v, size_t cols = 0) {
  hsize_t dims[2] = {cols ? v.size() / cols : v.size(), cols};
  Closer space{Check(H5Screate_simple(cols ? 2 : 1, dims, nullptr), "dataspace " + name)};
  Closer d{Check(H5Dcreate2(parent, name.c_str(), H5T_NATIVE_DOUBLE, space.id, H5P_DEFAULT,
                            H5P_DEFAULT, H5P_DEFAULT),
                 "dataset " + name)};
  if (!v.empty()) Check(H5Dwrite(d.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "write " + name);
}

// The store's reduced-table columns (measurements/sweep.h), in its order and units.
void WriteCurves(hid_t g, const std::vector<Features>& bins) {
  for (const ReducedColumn& c : MakeReducedTable(bins).columns) Dataset(g, c.name, c.values);
}

// Orbits of every bin, each padded with NaN to the longest (bins x samples), in um.
void WriteOrbits(hid_t g, const std::vector<SynchronousRecord>& orbits, const std::string& prefix) {
  size_t cols = 0;
  for (const auto& o : orbits) cols = std::max(cols, o.x.size());
  if (cols == 0) return;
  std::vector<double> x, y, rpm;
  for (const auto& o : orbits) {
    for (size_t i = 0; i < cols; ++i) {
      x.push_back(i < o.x.size() ? o.x[i] * 1e6 : NAN);
      y.push_back(i < o.y.size() ? o.y[i] * 1e6 : NAN);
    }
    double r = 0.0;
    for (double v : o.rpm) r += v / std::max<size_t>(1, o.rpm.size());
    rpm.push_back(r);
  }
  Dataset(g, prefix + "x_um", x, cols);
  Dataset(g, prefix + "y_um", y, cols);
  Dataset(g, prefix + "speed_rpm", rpm);
}

// Full spectra of every bin (bins x orders, um pk-pk) and their order grid; a bin without one
// (no revolutions) is a row of NaN.
void WriteSpectra(hid_t g, const std::vector<FullSpectrum>& spectra) {
  std::vector<double> order;
  for (const FullSpectrum& f : spectra)
    if (!f.order.empty()) order = f.order;
  if (order.empty()) return;
  std::vector<double> amp;
  for (const FullSpectrum& f : spectra) {
    for (std::size_t k = 0; k < order.size(); ++k)
      amp.push_back(f.order == order ? f.amp_pp[k] * 1e6 : NAN);
  }
  Dataset(g, "full_spectrum_order", order);
  Dataset(g, "full_spectrum_amp_pp_um", amp, order.size());
}

}  // namespace

bool WriteFitH5(const std::string& path, const FitRun& run, std::string* error) {
  TemporaryFile temporary(path);
  if (!temporary.Ready(error)) return false;
  const std::filesystem::path tmp = temporary.path();
  std::lock_guard<std::recursive_mutex> lock(Hdf5Lock());  // util/hdf5_lock.h
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  try {
    {
      Closer f{Check(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                     "create " + tmp.string())};
      Attr(f.id, "format", std::string("rubid-fit"));
      Attr(f.id, "format_version", 1.0);
      Attr(f.id, "rubid_version", std::string(RUBID_VERSION));
      Attr(f.id, "config", run.config.source);
      Closer sweeps{Group(f.id, "sweeps")};
      for (const auto* list : {&run.fitted, &run.heldout}) {
        for (const FitSweep& s : *list) {
          Closer g{Group(sweeps.id, s.name)};
          Attr(g.id, "file", s.file);
          Attr(g.id, "direction", std::string(DirectionName(s)));
          Attr(g.id, "clearance_m", s.clearance_m);
          Attr(g.id, "synthetic", s.synthetic ? 1.0 : 0.0);
          Attr(g.id, "heldout", list == &run.heldout ? 1.0 : 0.0);
          Attr(g.id, "noise_m", s.noise_m);
          Closer m{Group(g.id, "measured")};
          WriteCurves(m.id, s.measured);
          WriteSpectra(m.id, s.measured_spectra);
          if (!s.measured_orbits.empty()) {
            std::vector<double> bins(s.orbit_bins.begin(), s.orbit_bins.end());
            Dataset(m.id, "orbit_bin", bins);
            WriteOrbits(m.id, s.measured_orbits, "orbit_");
          }
          Closer fg{Group(g.id, "fitted")};
          for (const LawFit& law : run.laws) {
            for (const SweepFit& sf : law.sweeps) {
              if (sf.name != s.name || !sf.ok) continue;
              Closer lg{Group(fg.id, std::string(LawName(law.law)))};
              WriteCurves(lg.id, sf.fitted);
              WriteOrbits(lg.id, sf.orbits, "orbit_");
              WriteSpectra(lg.id, sf.spectra);
              const size_t nf = run.config.features.size();
              Dataset(lg.id, "residual", sf.residuals, nf);
              Dataset(lg.id, "sigma", sf.sigma, nf);
              Dataset(lg.id, "sigma_model", sf.sigma_model, nf);
            }
          }
        }
      }
      Closer models{Group(f.id, "models")};
      for (const LawFit& law : run.laws) {
        Closer g{Group(models.id, std::string(LawName(law.law)))};
        Attr(g.id, "fitted", law.ok ? 1.0 : 0.0);
        Attr(g.id, "cost", law.ok ? law.cost : NAN);
        Attr(g.id, "rms", law.ok ? law.rms : NAN);
        Attr(g.id, "n_residuals", law.n_residuals);
        Attr(g.id, "n_parameters", law.n_parameters);
        std::string names;
        std::vector<double> value, se, lo, hi;
        for (const ParameterEstimate& p : law.parameters) {
          names += (names.empty() ? "" : ",") + p.name;
          value.push_back(p.value);
          se.push_back(p.std_error >= 0 ? p.std_error : NAN);
          lo.push_back(p.std_error >= 0 ? p.ci_lower : NAN);
          hi.push_back(p.std_error >= 0 ? p.ci_upper : NAN);
        }
        Attr(g.id, "parameter_names", names);
        Dataset(g.id, "value", value);
        Dataset(g.id, "stderr", se);
        Dataset(g.id, "ci95_lower", lo);
        Dataset(g.id, "ci95_upper", hi);
        std::vector<double> corr;
        for (const auto& row : law.correlation) corr.insert(corr.end(), row.begin(), row.end());
        if (!corr.empty()) Dataset(g.id, "correlation", corr, law.correlation.size());
        Dataset(g.id, "singular_values", law.singular_values);
        // The profile-likelihood paths ([uncertainty] profile): what result.json holds, so that
        // a plot of cost against the parameter can be made from the HDF5 file alone.
        if (!law.profiles.empty()) {
          Closer pg{Group(g.id, "profile")};
          for (const ParameterProfile& pr : law.profiles) {
            Closer q{Group(pg.id, pr.name)};
            Attr(q.id, "ok", pr.ok ? 1.0 : 0.0);
            Attr(q.id, "message", pr.message);
            Attr(q.id, "threshold", pr.threshold);
            Attr(q.id, "scale", pr.scale);
            Attr(q.id, "estimate", pr.estimate);
            Attr(q.id, "ci95_lower", pr.ok && pr.lower_found ? pr.lower : NAN);
            Attr(q.id, "ci95_upper", pr.ok && pr.upper_found ? pr.upper : NAN);
            Attr(q.id, "lower_cost_found", pr.lower_cost_found ? 1.0 : 0.0);
            Attr(q.id, "rugged", pr.rugged ? 1.0 : 0.0);
            Attr(q.id, "best_value", pr.best_value);
            std::vector<double> value, cost, delta, converged;
            for (const ProfilePoint& pt : pr.points) {
              value.push_back(pt.value);
              cost.push_back(pt.cost);
              delta.push_back(pt.delta_chi2);
              converged.push_back(pt.converged ? 1.0 : 0.0);
            }
            Dataset(q.id, "value", value);
            Dataset(q.id, "cost", cost);
            Dataset(q.id, "delta_chi2", delta);
            Dataset(q.id, "converged", converged);
          }
        }
      }
      if (H5Fflush(f.id, H5F_SCOPE_GLOBAL) < 0) throw H5Error("flush " + tmp.string());
    }
  } catch (const std::exception& e) {
    *error = path + ": " + e.what();
    return false;
  }
  return temporary.Commit(error);
}

}  // namespace rubid
