// A study: many independent tasks generated from a TOML file (docs/studies.md) — stepped sweeps
// over a grid or Sobol design of model parameters, or fits of a folder of measurement stores.
// The task list is ordered and hashed: results go out in task order, and a checkpoint names the
// task list it belongs to.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "rubid/fit/config.h"
#include "rubid/model/model.h"
#include "rubid/simulate/sweep.h"
#include "rubid/simulate/synth.h"

namespace rubid {

enum class StudyKind { kSweep, kFit, kSyntheticFit };

// The speeds of every sweep task: stepped up from from_rpm to to_rpm, then (direction "both")
// back down from the top, the state carried over (rubid sweep's default).
struct StudySpeeds {
  double from_rpm = 1000.0;       // rpm
  double to_rpm = 2200.0;         // rpm
  double step_rpm = 50.0;         // rpm
  std::string direction = "both"; // "up", "down" or "both"
  std::vector<double> Up() const; // from low to high, rpm
  bool IsValid(std::string* why) const;
};

enum class StudyDirections { kAlternate, kUp, kDown, kBoth };
std::string_view StudyDirectionsName(StudyDirections d);  // "alternate", "up", "down", "both"

// One task: a sweep of the base model with these parameters set (SI), or a fit of one store.
struct StudyTask {
  int index = 0;
  std::string label;                                // "Kc=500k mu=0.1", or the store's path
  std::vector<std::pair<std::string, double>> set;  // sweep: parameter name -> value, SI
  std::string store;                                // fit: the measurement store
  std::uint64_t seed = 0;                           // synthetic-fit: the record's noise seed
  ContactLaw law = ContactLaw::kPiecewiseLinear;    // synthetic-fit: the law that makes the record
};

struct Study {
  std::string source;  // the file, for messages
  StudyKind kind = StudyKind::kSweep;
  // kind = "sweep"
  Model base;          // law and fixed settings
  StudySpeeds speeds;
  SweepOptions sweep;  // settle_revs, measure_revs, samples_per_rev from the file
  // kind = "synthetic-fit": truths as a sweep study's (base, grid, Sobol) times seeds, each
  // record made like this (model and seed set per task), imported and fitted with `fit`
  SynthOptions synth;
  // The generating laws (law = "..." or a list): each truth is made with each, laws slowest;
  // the fitted laws default to these (several: the confusion study's columns, task.h).
  std::vector<ContactLaw> generating;
  // Which records a truth gets: alternate (odd tasks a run-down, even ones a run-up), up,
  // down, or both (a run-up and a run-down, fitted together as a lab's up-and-down sweeps are).
  StudyDirections directions = StudyDirections::kAlternate;
  // kind = "fit", "synthetic-fit": the fit config (data replaced task by task), one thread
  FitConfig fit;
  std::string fit_config_text;  // what was read, for the hash
  // profile = [...] in the study file: the parameters profiled instead of the config's
  // uncertainty.profile ([] none: the ranking does not use them, a confusion study is faster)
  bool profile_set = false;
  std::vector<StudyTask> tasks;
  std::uint64_t hash = 0;  // of the settings and the task list (TaskListHash)
};

// Reads a study file; errors name the file, the line and the key (or the setting and value).
bool LoadStudy(const std::string& path, Study* study, std::string* error);
// The same from text; name stands for the file, relative paths are taken against base_dir.
bool ParseStudy(const std::string& text, const std::string& name, const std::string& base_dir,
                Study* study, std::string* error);

// FNV-1a over a canonical text of every setting that changes a task's result and of each task:
// equal hashes mean the same tasks with the same results (comments and key order do not count).
std::uint64_t TaskListHash(const Study& study);
std::string HashHex(std::uint64_t h);

}  // namespace rubid
