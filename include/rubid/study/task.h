// One task's result, what it costs to run one, and its one-line text form (the checkpoint's
// journal lines and the MPI messages carry the same bytes, so a result is the same wherever it
// ran).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "rubid/study/study.h"

namespace rubid {

struct TaskResult {
  int index = -1;
  bool ok = false;
  std::string error;  // when !ok: why, as the failing step said it
  std::vector<std::pair<std::string, double>> numbers;  // column name (with unit) -> value
  std::vector<std::pair<std::string, std::string>> strings;
};

// A parameter's column name: its unit appended ("Kc" in N/m -> "Kc_N_per_m", "d" -> "d_m"); a
// parameter without a unit keeps its name ("mu").
std::string StudyColumn(const std::string& parameter);

// Runs task `index` of the study. Never throws: a failure (invalid model, a simulation that
// fails, a store that cannot be read or fitted) is a result with ok = false and the error.
TaskResult RunStudyTask(const Study& study, int index);

// One line, no newline inside; doubles as hexadecimal floats (exact). Parse returns false on
// anything else (a torn journal line).
std::string SerializeTaskResult(const TaskResult& r);
bool ParseTaskResult(const std::string& line, TaskResult* r);

}  // namespace rubid
