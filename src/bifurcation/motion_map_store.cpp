#include "rubid/bifurcation/motion_map_store.h"

#include <hdf5.h>

#include <mutex>
#include <vector>

#include "measurements/hdf5_io.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/hdf5_lock.h"

namespace rubid {
namespace {

// "d_m", "Kc_N_m", "mu_1": a parameter's dataset name with its SI unit.
std::string SiColumn(const std::string& name) {
  std::string unit(ParameterUnit(name));
  for (char& ch : unit) {
    if (ch == '/' || ch == '.' || ch == '^') ch = '_';
  }
  return name + "_" + (unit == "-" ? "1" : unit);
}

void WriteDirection(hid_t file, const std::string& name, const std::vector<MotionCell>& cells,
                    size_t rows, size_t cols) {
  h5::Handle g = h5::CreateGroup(file, name);
  std::vector<double> period, ppx, ppy, lle;
  std::vector<std::string> motion, message;
  for (const MotionCell& c : cells) {
    period.push_back(c.period);
    ppx.push_back(c.pp_x * 1e6);
    ppy.push_back(c.pp_y * 1e6);
    lle.push_back(c.lle_per_rev);
    motion.push_back(MotionName(c.motion, c.period));
    message.push_back(c.message);
  }
  h5::WriteDoubles2D(g.get(), "period_revs", period, rows, cols);
  h5::WriteDoubles2D(g.get(), "pp_x_um", ppx, rows, cols);
  h5::WriteDoubles2D(g.get(), "pp_y_um", ppy, rows, cols);
  h5::WriteDoubles2D(g.get(), "lle_per_rev", lle, rows, cols);
  // Strings flattened row-major (HDF5 string helpers are 1-D); attribute "shape" gives the grid.
  h5::WriteStrings(g.get(), "motion", motion);
  h5::WriteStrings(g.get(), "message", message);
  h5::WriteAttr(g.get(), "shape", std::vector<double>{double(rows), double(cols)});
}

}  // namespace

bool WriteMotionMapH5(const std::string& path, const MotionMap& map, const Model& model,
                      std::string* error) {
  TemporaryFile temporary(path);
  if (!temporary.Ready(error)) return false;
  std::lock_guard<std::recursive_mutex> lock(Hdf5Lock());
  h5::Silence();
  try {
    {
      h5::Handle f(H5Fcreate(temporary.path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
      if (!f.valid()) h5::Fail("create " + temporary.path());
      h5::WriteAttr(f.get(), "format", std::string("rubid-motion-map"));
      h5::WriteAttr(f.get(), "format_version", 1);
      h5::WriteAttr(f.get(), "law", std::string(LawName(model.law)));
      h5::WriteAttr(f.get(), "parameter", map.parameter);
      h5::WriteAttr(f.get(), "parameter_unit", std::string(ParameterUnit(map.parameter)));
      h5::WriteAttr(f.get(), "swept", map.swept);
      if (map.SweptIsSpeed()) {
        h5::WriteDoubles(f.get(), "speed_rpm", map.swept_values, {});
      } else {
        h5::WriteAttr(f.get(), "swept_unit", std::string(ParameterUnit(map.swept)));
        h5::WriteAttr(f.get(), "speed_rpm", map.fixed_rpm);
        h5::WriteDoubles(f.get(), SiColumn(map.swept), map.swept_values, {});
      }
      h5::WriteDoubles(f.get(), SiColumn(map.parameter), map.values, {});
      WriteDirection(f.get(), "up", map.up, map.values.size(), map.swept_values.size());
      WriteDirection(f.get(), "down", map.down, map.values.size(), map.swept_values.size());
      f.Close("close " + path);
    }
  } catch (const h5::H5Failure& e) {
    if (error) *error = path + ": " + e.what();
    return false;
  }
  return temporary.Commit(error);
}

}  // namespace rubid
