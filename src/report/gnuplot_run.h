// Running gnuplot: a private temporary folder for its script and data, and a child process
// whose output goes to a log file (read back for the error message when it fails).
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "rubid/report/plots.h"

namespace rubid::report_internal {

// A private temporary folder, removed with everything in it when it goes out of scope.
// path() is empty when it could not be created (errno says why).
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// What every figure job starts with: the gnuplot program found on PATH (or as given) and a
// private folder for its script and data files.
struct GnuplotJob {
  std::string gnuplot;  // the program's full path
  TempDir tmp;
  // Fails with what a user needs to know: gnuplot missing (how to install it), or no folder.
  bool Start(const PlotOptions& options, std::string* error);
};

// Runs program (a path) with args, stdin from /dev/null, stdout and stderr into log; returns
// its exit status, or -1 (error says why) when it could not start or was killed.
int RunProgram(const std::string& program, const std::vector<std::string>& args,
               const std::string& log, std::string* error);

// gnuplot single-quoted string: only ' needs escaping, as ''.
std::string Q(const std::string& s);
// A number for a script or data file ("NaN" for anything not finite).
std::string Num(double v);

// Okabe-Ito colours, safe for colour-blind readers; fixed per law so that figures agree.
std::string LawColour(const std::string& law, std::size_t index);

// A gnuplot script and its data files, written into a temporary folder.
class ScriptBuilder {
 public:
  ScriptBuilder(const std::string& dir, const PlotOptions& o) : dir_(dir), o_(o) {}

  // Writes a data file of columns; returns its name (relative to the script's folder).
  // close_loop repeats the first row at the end. block_rows > 0: a blank line after every
  // block_rows rows (gnuplot's separate lines of one file).
  std::string Data(const std::vector<std::vector<double>>& columns, bool close_loop = false,
                   std::size_t block_rows = 0);
  // Starts a figure: the SVG terminal (or pngcairo for PlotFormat::kPng), w x h px.
  void Terminal(int w, int h, const std::string& output, PlotFormat format = PlotFormat::kSvg);

  std::ostringstream& s() { return s_; }
  const std::string& failed() const { return failed_; }
  const PlotOptions& options() const { return o_; }

 private:
  std::string dir_;
  const PlotOptions& o_;
  std::ostringstream s_;
  int n_data_ = 0;
  std::string failed_;
};

// Runs gnuplot on the script in dir (which is where its data files are), then reads back
// each figure's file (by PlotFile::name) into PlotFile::svg. `what` names the figures in
// the error ("the report's figures").
bool RunGnuplot(const std::string& gnuplot, const std::string& dir, const std::string& script,
                const std::string& what, std::vector<PlotFile>* figures, std::string* error);

}  // namespace rubid::report_internal
