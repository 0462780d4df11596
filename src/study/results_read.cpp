// Reading results.h5 back: every dataset of the root group is a column, typed by its HDF5 class.
#include <hdf5.h>

#include <filesystem>
#include <stdexcept>

#include "rubid/study/results.h"
#include "rubid/util/hdf5_lock.h"

namespace rubid {
namespace {

struct H5 {
  hid_t id;
  herr_t (*close)(hid_t);
  ~H5() {
    if (id >= 0) close(id);
  }
};

std::string Attr(hid_t file, const char* name) {
  if (H5Aexists(file, name) <= 0) return "";
  H5 a{H5Aopen(file, name, H5P_DEFAULT), H5Aclose};
  H5 type{H5Aget_type(a.id), H5Tclose};
  if (H5Tget_class(type.id) != H5T_STRING || H5Tis_variable_str(type.id) > 0) return "";
  std::string v(H5Tget_size(type.id), '\0');
  H5 mem{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(mem.id, v.size());
  if (H5Aread(a.id, mem.id, v.data()) < 0) return "";
  return v.substr(0, v.find('\0'));
}

std::vector<std::string> NamesOf(hid_t file) {
  std::vector<std::string> names;
  H5Literate(file, H5_INDEX_NAME, H5_ITER_INC, nullptr,
              [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
                static_cast<std::vector<std::string>*>(data)->push_back(name);
                return 0;
              },
              &names);
  return names;
}

// One column: its length, and its cells as doubles or as strings (fixed-length, NUL-padded).
struct Column {
  H5T_class_t cls = H5T_NO_CLASS;
  std::vector<double> numbers;
  std::vector<std::string> strings;
};

Column ReadColumn(hid_t file, const std::string& name) {
  H5 ds{H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose};
  if (ds.id < 0) throw std::runtime_error(name + ": not a dataset");
  H5 space{H5Dget_space(ds.id), H5Sclose};
  hsize_t n = 0;
  if (H5Sget_simple_extent_ndims(space.id) != 1) throw std::runtime_error(name + ": not a 1-D column");
  H5Sget_simple_extent_dims(space.id, &n, nullptr);
  H5 type{H5Dget_type(ds.id), H5Tclose};
  Column c;
  c.cls = H5Tget_class(type.id);
  if (c.cls == H5T_FLOAT || c.cls == H5T_INTEGER) {
    c.numbers.resize(n);
    if (n && H5Dread(ds.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.numbers.data()) < 0)
      throw std::runtime_error(name + ": cannot read");
  } else if (c.cls == H5T_STRING && H5Tis_variable_str(type.id) <= 0) {
    const size_t width = H5Tget_size(type.id);
    std::vector<char> buf(width * n + 1, '\0');
    if (n && H5Dread(ds.id, type.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
      throw std::runtime_error(name + ": cannot read");
    for (size_t i = 0; i < n; ++i) {
      std::string s(buf.data() + i * width, width);
      c.strings.push_back(s.substr(0, s.find('\0')));
    }
  } else {
    throw std::runtime_error(name + ": a column of neither numbers nor fixed-length strings");
  }
  return c;
}

void Read(const std::string& path, StudyResults* out) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw std::runtime_error("no such file");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw std::runtime_error("not an HDF5 file");
  H5 file{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  if (file.id < 0) throw std::runtime_error("cannot open");
  const std::string format = Attr(file.id, "format");
  if (format != "rubid study results 1")
    throw std::runtime_error("not the results of a rubid study (format attribute '" + format +
                             "', expected 'rubid study results 1')");
  StudyResults r;
  r.path = path;
  r.kind = Attr(file.id, "kind");
  if (r.kind != "sweep" && r.kind != "fit" && r.kind != "synthetic-fit")
    throw std::runtime_error("kind '" + r.kind + "': unknown (expected sweep, fit or synthetic-fit)");
  r.task_list_hash = Attr(file.id, "task_list_hash");
  r.study_file = Attr(file.id, "study_file");
  r.covered_rule = Attr(file.id, "covered");
  size_t rows = 0;
  bool first = true;
  for (const std::string& name : NamesOf(file.id)) {
    Column c = ReadColumn(file.id, name);
    const size_t n = c.cls == H5T_STRING ? c.strings.size() : c.numbers.size();
    if (!first && n != rows)
      throw std::runtime_error(name + ": " + std::to_string(n) + " rows, other columns " + std::to_string(rows));
    rows = n, first = false;
    if (name == "task" || name == "ok") {
      if (c.cls != H5T_INTEGER) throw std::runtime_error(name + ": expected integers");
      auto& v = name == "task" ? r.task : r.ok;
      for (double x : c.numbers) v.push_back(static_cast<int>(x));
    } else if (name == "label" || name == "error") {
      if (c.cls != H5T_STRING) throw std::runtime_error(name + ": expected strings");
      (name == "label" ? r.label : r.error) = std::move(c.strings);
    } else if (c.cls == H5T_STRING) {
      r.string_names.push_back(name);
      r.strings.push_back(std::move(c.strings));
    } else {
      r.number_names.push_back(name);
      r.numbers.push_back(std::move(c.numbers));
    }
  }
  if (r.task.size() != rows || r.ok.size() != rows || r.label.size() != rows || r.error.size() != rows)
    throw std::runtime_error("the columns task, ok, label and error are required");
  *out = std::move(r);
}

}  // namespace

const std::vector<double>* StudyResults::Numbers(const std::string& name) const {
  for (size_t i = 0; i < number_names.size(); ++i) {
    if (number_names[i] == name) return &numbers[i];
  }
  return nullptr;
}

const std::vector<std::string>* StudyResults::Strings(const std::string& name) const {
  for (size_t i = 0; i < string_names.size(); ++i) {
    if (string_names[i] == name) return &strings[i];
  }
  return nullptr;
}

bool ReadStudyResults(const std::string& path, StudyResults* results, std::string* error) {
  std::lock_guard<std::recursive_mutex> lock(Hdf5Lock());
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  try {
    Read(path, results);
    return true;
  } catch (const std::exception& e) {
    *error = path + ": " + e.what();
    return false;
  }
}

}  // namespace rubid
