// A study's results.h5 read back (rubid report): the columns as run.h's writer made them, one
// element per task in task order.
#pragma once

#include <string>
#include <vector>

namespace rubid {

struct StudyResults {
  std::string path;
  std::string kind;            // "sweep", "fit" or "synthetic-fit"
  std::string task_list_hash;  // 16 hex digits
  std::string study_file;      // the study file it was run from (absolute), "" in older files
  std::string covered_rule;    // synthetic-fit: which interval the .covered columns test, "" in older files
  std::vector<int> task, ok;   // ok: 0/1
  std::vector<std::string> label, error;
  std::vector<std::string> number_names;   // the float64 columns, by name
  std::vector<std::vector<double>> numbers;
  std::vector<std::string> string_names;   // the string columns other than label and error
  std::vector<std::vector<std::string>> strings;

  std::size_t rows() const { return task.size(); }
  // The column of that name, nullptr when there is none.
  const std::vector<double>* Numbers(const std::string& name) const;
  const std::vector<std::string>* Strings(const std::string& name) const;
};

// Reads results.h5. Fails, naming the file and the problem, on a file that is not HDF5, not a
// rubid study's results (its format attribute), of an unknown kind, or with columns of
// differing lengths.
bool ReadStudyResults(const std::string& path, StudyResults* results, std::string* error);

}  // namespace rubid
