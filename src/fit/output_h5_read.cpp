// Reading fit.h5's curves back for the report (ReadFitH5Curves, output.h).
#include <hdf5.h>

#include <mutex>

#include "../measurements/hdf5_io.h"
#include "rubid/fit/output.h"
#include "rubid/util/hdf5_lock.h"

namespace rubid {
namespace {

using h5::H5Failure;
using h5::Handle;

// A dataset of any rank as doubles, row-major; empty when absent.
std::vector<double> ReadAll(hid_t g, const std::string& name) {
  if (!h5::Exists(g, name)) return {};
  Handle d(H5Dopen2(g, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) h5::Fail("dataset " + name);
  Handle space(H5Dget_space(d.get()), H5Sclose);
  const hssize_t n = space.valid() ? H5Sget_simple_extent_npoints(space.get()) : -1;
  if (n < 0 || n > (1 << 28)) throw H5Failure("dataset " + name + ": bad size");
  std::vector<double> v(static_cast<std::size_t>(n));
  if (n > 0 && H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    h5::Fail("reading " + name);
  return v;
}

FitH5Curves ReadCurves(hid_t g) {
  FitH5Curves c;
  c.speed_rpm = ReadAll(g, "speed_rpm");
  c.amp_1x_x_um = ReadAll(g, "amp_1x_x_um");
  c.amp_1x_y_um = ReadAll(g, "amp_1x_y_um");
  c.phase_1x_x_deg = ReadAll(g, "phase_1x_x_deg");
  c.phase_1x_y_deg = ReadAll(g, "phase_1x_y_deg");
  c.mean_x_um = ReadAll(g, "mean_x_um");
  c.mean_y_um = ReadAll(g, "mean_y_um");
  c.spectrum_order = ReadAll(g, "full_spectrum_order");
  c.spectrum_amp_pp_um = ReadAll(g, "full_spectrum_amp_pp_um");
  const std::size_t n = c.speed_rpm.size();
  for (const auto* v : {&c.amp_1x_x_um, &c.amp_1x_y_um, &c.phase_1x_x_deg, &c.phase_1x_y_deg, &c.mean_x_um, &c.mean_y_um})
    if (!v->empty() && v->size() != n) throw H5Failure("columns of unequal length");
  if (c.spectrum_amp_pp_um.size() != n * c.spectrum_order.size()) {
    c.spectrum_order.clear();  // not one line per bin: left out
    c.spectrum_amp_pp_um.clear();
  }
  return c;
}

}  // namespace

bool ReadFitH5Curves(const std::string& path, std::vector<FitH5Sweep>* sweeps, std::string* error) {
  sweeps->clear();
  std::lock_guard<std::recursive_mutex> lock(Hdf5Lock());
  h5::Silence();
  try {
    Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!f.valid()) h5::Fail("cannot open");
    if (!h5::HasAttr(f.get(), "format") || h5::ReadAttrString(f.get(), "format") != "rubid-fit")
      throw H5Failure("not a rubid fit.h5 (no format = \"rubid-fit\")");
    Handle all = h5::OpenGroup(f.get(), "sweeps");
    for (const std::string& name : h5::Children(all.get())) {
      Handle g = h5::OpenGroup(all.get(), name);
      FitH5Sweep s;
      s.name = name;
      try {
        if (h5::HasAttr(g.get(), "direction")) s.direction = h5::ReadAttrString(g.get(), "direction");
        if (h5::HasAttr(g.get(), "clearance_m")) s.clearance_m = h5::ReadAttrDouble(g.get(), "clearance_m");
        if (h5::Exists(g.get(), "measured")) s.measured = ReadCurves(h5::OpenGroup(g.get(), "measured").get());
        if (h5::Exists(g.get(), "fitted")) {
          Handle fitted = h5::OpenGroup(g.get(), "fitted");
          for (const std::string& law : h5::Children(fitted.get()))
            s.fitted.emplace_back(law, ReadCurves(h5::OpenGroup(fitted.get(), law).get()));
        }
      } catch (const H5Failure& e) {
        throw H5Failure("/sweeps/" + name + ": " + e.what());
      }
      sweeps->push_back(std::move(s));
    }
  } catch (const H5Failure& e) {
    if (error) *error = path + ": " + e.what();
    sweeps->clear();
    return false;
  }
  return true;
}

}  // namespace rubid
