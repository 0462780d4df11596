// The motion map's HDF5 file: what is written reads back as the map (axes, 2-D datasets in
// [value][speed] order, motion names, messages), and a path that cannot be written is an error
// naming it with nothing left behind.
#include "rubid/bifurcation/motion_map_store.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <vector>

#include "cli_test_support.h"
#include "measurements/hdf5_io.h"

namespace rubid {
namespace {

namespace fs = std::filesystem;

MotionMap SmallMap() {
  MotionMapOptions o;
  o.sweep.settle_revs = 60;
  o.sweep.measure_revs = 12;
  o.from_rpm = 1500;
  o.to_rpm = 1800;
  o.step_rpm = 100;
  o.parameter = "d";
  o.param_from = 0.1e-3;
  o.param_to = 3e-3;
  o.param_count = 2;
  MotionMap map;
  std::string why;
  EXPECT_TRUE(ComputeMotionMap(Model{}, o, &map, &why)) << why;
  map.down[1].motion = MotionType::kFailed;  // a failed cell carries its message
  map.down[1].message = "budget, at 1600 rpm";
  return map;
}

std::vector<double> Read2D(hid_t f, const std::string& name, hsize_t* rows, hsize_t* cols) {
  h5::Handle set(H5Dopen2(f, name.c_str(), H5P_DEFAULT), H5Dclose);
  h5::Handle space(H5Dget_space(set.get()), H5Sclose);
  hsize_t dims[2] = {0, 0};
  EXPECT_EQ(H5Sget_simple_extent_ndims(space.get()), 2) << name;
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  *rows = dims[0];
  *cols = dims[1];
  std::vector<double> v(dims[0] * dims[1]);
  H5Dread(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  return v;
}

TEST(MotionMapStore, ReadsBackAsTheMap) {
  const MotionMap map = SmallMap();
  const fs::path dir = test::TempDir("rubid_map_store_", "back");
  const std::string path = (dir / "m.h5").string();
  std::string error;
  ASSERT_TRUE(WriteMotionMapH5(path, map, Model{}, &error)) << error;
  h5::Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  ASSERT_TRUE(f.valid());
  EXPECT_EQ(h5::ReadAttrString(f.get(), "format"), "rubid-motion-map");
  EXPECT_EQ(h5::ReadAttrString(f.get(), "parameter"), "d");
  EXPECT_EQ(h5::ReadAttrString(f.get(), "swept"), "speed");
  EXPECT_EQ(h5::ReadDoubles(f.get(), "speed_rpm"), map.swept_values);
  EXPECT_EQ(h5::ReadDoubles(f.get(), "d_m"), map.values);
  const size_t ns = map.swept_values.size();
  for (const char* dir_name : {"up", "down"}) {
    const std::vector<MotionCell>& cells = std::string(dir_name) == "up" ? map.up : map.down;
    hsize_t rows = 0, cols = 0;
    const std::vector<double> pp = Read2D(f.get(), std::string(dir_name) + "/pp_y_um", &rows, &cols);
    EXPECT_EQ(rows, map.values.size());
    EXPECT_EQ(cols, ns);
    h5::Handle g = h5::OpenGroup(f.get(), dir_name);
    const std::vector<std::string> motion = h5::ReadStrings(g.get(), "motion");
    const std::vector<std::string> message = h5::ReadStrings(g.get(), "message");
    ASSERT_EQ(motion.size(), cells.size());
    for (size_t i = 0; i < cells.size(); ++i) {
      EXPECT_EQ(pp[i], cells[i].pp_y * 1e6) << i;
      EXPECT_EQ(motion[i], MotionName(cells[i].motion, cells[i].period)) << i;
      EXPECT_EQ(message[i], cells[i].message) << i;
    }
  }
}

TEST(MotionMapStore, UnwritablePathIsAnErrorNamingIt) {
  const MotionMap map = SmallMap();
  const fs::path dir = test::TempDir("rubid_map_store_", "bad");
  std::string error;
  EXPECT_FALSE(WriteMotionMapH5(dir.string(), map, Model{}, &error));  // a folder
  EXPECT_NE(error.find(dir.string()), std::string::npos) << error;
  EXPECT_FALSE(WriteMotionMapH5((dir / "missing" / "m.h5").string(), map, Model{}, &error));
  EXPECT_FALSE(fs::exists(dir / "missing"));
}

}  // namespace
}  // namespace rubid
