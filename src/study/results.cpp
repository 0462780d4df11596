// results.h5 and results.csv: one row per task in task order. The HDF5 file records no
// modification times (H5Pset_obj_track_times off), so equal results give equal bytes.
#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <unordered_map>
#include <ostream>
#include <stdexcept>

#include "rubid/study/run.h"
#include "rubid/util/atomic_write.h"
#include "rubid/util/hdf5_lock.h"

namespace rubid {
namespace {

// The union of the names in order of first appearance, task by task, and the table: one
// vector per column, a row per task (NaN / "" where a task has no such name). One pass over
// the entries, with a map from name to column.
struct Columns {
  std::vector<std::string> numbers, strings;
  std::vector<std::vector<double>> number_cells;
  std::vector<std::vector<std::string>> string_cells;
};

Columns Tabulate(const std::vector<TaskResult>& results) {
  Columns c;
  std::unordered_map<std::string, size_t> at_n, at_s;
  const size_t rows = results.size();
  for (size_t i = 0; i < rows; ++i) {
    for (const auto& [n, v] : results[i].numbers) {
      auto [it, fresh] = at_n.emplace(n, c.numbers.size());
      if (fresh) {
        c.numbers.push_back(n);
        c.number_cells.emplace_back(rows, std::nan(""));
      }
      c.number_cells[it->second][i] = v;
    }
    for (const auto& [n, v] : results[i].strings) {
      auto [it, fresh] = at_s.emplace(n, c.strings.size());
      if (fresh) {
        c.strings.push_back(n);
        c.string_cells.emplace_back(rows);
      }
      c.string_cells[it->second][i] = v;
    }
  }
  return c;
}

struct H5 {
  hid_t id;
  herr_t (*close)(hid_t);
  ~H5() {
    if (id >= 0) close(id);
  }
};

void Check(bool ok, const std::string& what) {
  if (!ok) throw std::runtime_error("HDF5: cannot write " + what);
}

void WriteDataset(hid_t file, hid_t dcpl, const std::string& name, hid_t type, hid_t mem, size_t n,
                  const void* data) {
  const hsize_t dims[1] = {n};
  H5 space{H5Screate_simple(1, dims, nullptr), H5Sclose};
  H5 ds{H5Dcreate2(file, name.c_str(), type, space.id, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose};
  Check(ds.id >= 0, name);
  if (n > 0) Check(H5Dwrite(ds.id, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0, name);
}

void WriteStrings(hid_t file, hid_t dcpl, const std::string& name, const std::vector<std::string>& v) {
  size_t width = 1;
  for (const auto& s : v) width = std::max(width, s.size());
  std::vector<char> buf(width * v.size(), '\0');
  for (size_t i = 0; i < v.size(); ++i) std::copy(v[i].begin(), v[i].end(), buf.begin() + i * width);
  H5 type{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(type.id, width);
  H5Tset_strpad(type.id, H5T_STR_NULLPAD);
  H5Tset_cset(type.id, H5T_CSET_UTF8);
  WriteDataset(file, dcpl, name, type.id, type.id, v.size(), buf.data());
}

void WriteAttr(hid_t obj, const std::string& name, const std::string& v) {
  H5 type{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(type.id, std::max<size_t>(1, v.size()));
  H5 space{H5Screate(H5S_SCALAR), H5Sclose};
  H5 a{H5Acreate2(obj, name.c_str(), type.id, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  Check(a.id >= 0 && H5Awrite(a.id, type.id, v.c_str()) >= 0, "attribute " + name);
}

void WriteH5(const std::string& path, const Study& study, const std::vector<TaskResult>& rows,
             const Columns& cols) {
  std::lock_guard<std::recursive_mutex> lock(Hdf5Lock());
  H5 fcpl{H5Pcreate(H5P_FILE_CREATE), H5Pclose};
  H5Pset_obj_track_times(fcpl.id, false);
  H5 dcpl{H5Pcreate(H5P_DATASET_CREATE), H5Pclose};
  H5Pset_obj_track_times(dcpl.id, false);
  H5 file{H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.id, H5P_DEFAULT), H5Fclose};
  Check(file.id >= 0, path);
  WriteAttr(file.id, "format", "rubid study results 1");
  WriteAttr(file.id, "kind", study.kind == StudyKind::kSweep ? "sweep"
                             : study.kind == StudyKind::kFit ? "fit" : "synthetic-fit");
  WriteAttr(file.id, "task_list_hash", HashHex(study.hash));
  // The study file, for rubid report (absolute: the report may run from another folder).
  std::error_code ec;
  const std::filesystem::path source = std::filesystem::absolute(study.source, ec);
  WriteAttr(file.id, "study_file", ec ? study.source : source.lexically_normal().string());
  if (study.kind == StudyKind::kSyntheticFit)  // rubid/fit/coverage.h's rule, for rubid report
    WriteAttr(file.id, "covered", "the profile's where both its ends were found, else Wald's; beta within a turn");
  std::vector<int> task, ok;
  std::vector<std::string> label, error;
  for (const auto& r : rows) {
    task.push_back(r.index);
    ok.push_back(r.ok ? 1 : 0);
    label.push_back(study.tasks[r.index].label);
    error.push_back(r.error);
  }
  WriteDataset(file.id, dcpl.id, "task", H5T_STD_I32LE, H5T_NATIVE_INT, task.size(), task.data());
  WriteDataset(file.id, dcpl.id, "ok", H5T_STD_I8LE, H5T_NATIVE_INT, ok.size(), ok.data());
  WriteStrings(file.id, dcpl.id, "label", label);
  WriteStrings(file.id, dcpl.id, "error", error);
  for (size_t j = 0; j < cols.numbers.size(); ++j) {
    const auto& v = cols.number_cells[j];
    WriteDataset(file.id, dcpl.id, cols.numbers[j], H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.size(), v.data());
  }
  for (size_t j = 0; j < cols.strings.size(); ++j)
    WriteStrings(file.id, dcpl.id, cols.strings[j], cols.string_cells[j]);
  Check(H5Fclose(file.id) >= 0, path);
  file.id = -1;
}

std::string Cell(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

void WriteCsv(std::ostream& os, const Study& study, const std::vector<TaskResult>& rows,
              const Columns& cols) {
  os << "task,label,ok,error";
  for (const auto& c : cols.numbers) os << ',' << Cell(c);
  for (const auto& c : cols.strings) os << ',' << Cell(c);
  os << '\n';
  char buf[40];
  for (size_t i = 0; i < rows.size(); ++i) {
    const TaskResult& r = rows[i];
    os << r.index << ',' << Cell(study.tasks[r.index].label) << ',' << (r.ok ? 1 : 0) << ','
       << Cell(r.error);
    for (const auto& column : cols.number_cells) {
      const double x = column[i];
      os << ',';
      if (std::isfinite(x)) {
        std::snprintf(buf, sizeof buf, "%.10g", x);
        os << buf;
      } else if (!std::isnan(x)) {
        os << (x > 0 ? "inf" : "-inf");
      }
    }
    for (const auto& column : cols.string_cells) os << ',' << Cell(column[i]);
    os << '\n';
  }
}

}  // namespace

bool WriteStudyResults(const Study& study, const std::vector<TaskResult>& rows,
                       const std::string& dir, StudyOutcome* outcome, std::string* error) {
  namespace fs = std::filesystem;
  const Columns cols = Tabulate(rows);
  outcome->results_h5 = (fs::path(dir) / "results.h5").string();
  outcome->results_csv = (fs::path(dir) / "results.csv").string();
  try {
    TemporaryFile tmp(outcome->results_h5);
    if (!tmp.Ready(error)) return false;
    WriteH5(tmp.path(), study, rows, cols);
    if (!tmp.Commit(error)) return false;
  } catch (const std::exception& e) {
    *error = outcome->results_h5 + ": " + e.what();
    return false;
  }
  return WriteFileAtomic(outcome->results_csv,
                         [&](std::ostream& os) { WriteCsv(os, study, rows, cols); }, error);
}

}  // namespace rubid
