#include "gnuplot_run.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "rubid/report/plots.h"
#include "rubid/util/atomic_write.h"

extern char** environ;

namespace rubid {
namespace fs = std::filesystem;

bool FindGnuplot(const std::string& program, std::string* path, std::string* error) {
  const std::string hint =
      "the report's figures are drawn by gnuplot; install it (Debian: apt-get install "
      "gnuplot-nox) or name the program with --gnuplot PATH";
  if (program.find('/') != std::string::npos) {
    if (access(program.c_str(), X_OK) == 0 && fs::is_regular_file(program)) {
      *path = program;
      return true;
    }
    if (error) *error = "gnuplot program '" + program + "' does not exist or is not executable: " + hint;
    return false;
  }
  const char* env = std::getenv("PATH");
  std::stringstream dirs(env ? env : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const fs::path p = fs::path(dir.empty() ? "." : dir) / program;
    std::error_code ec;
    if (fs::is_regular_file(p, ec) && access(p.c_str(), X_OK) == 0) {
      *path = p.string();
      return true;
    }
  }
  if (error) *error = "gnuplot ('" + program + "') not found on PATH: " + hint;
  return false;
}

namespace report_internal {

TempDir::TempDir() {
  std::string tmpl = (fs::temp_directory_path() / "rubid-report-XXXXXX").string();
  if (mkdtemp(tmpl.data())) path_ = tmpl;
}

TempDir::~TempDir() {
  std::error_code ec;
  if (!path_.empty()) fs::remove_all(path_, ec);
}

int RunProgram(const std::string& program, const std::vector<std::string>& args,
               const std::string& log, std::string* error) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(program.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid;
  const int rc = posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    if (error) *error = "cannot start " + program + ": " + std::strerror(rc);
    return -1;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      if (error) *error = "waiting for " + program + ": " + std::strerror(errno);
      return -1;
    }
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (error) *error = program + " was killed by signal " + std::to_string(WTERMSIG(status));
  return -1;
}

std::string LawColour(const std::string& law, std::size_t index) {
  if (law == "piecewise") return "#D55E00";
  if (law == "rebound") return "#0072B2";
  if (law == "hunt-crossley") return "#009E73";
  static const char* extra[] = {"#CC79A7", "#E69F00", "#56B4E9", "#F0E442"};
  return extra[index % 4];
}

std::string Q(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "''";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out + "'";
}

// NaN is an undefined point to gnuplot: a line breaks there, so a bin without a value shows as a
// gap, not bridged (no `set datafile missing`, which would join across it).
std::string Num(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string ScriptBuilder::Data(const std::vector<std::vector<double>>& columns, bool close_loop,
                                std::size_t block_rows) {
  const std::string name = "d" + std::to_string(n_data_++) + ".dat";
  std::string text;
  const std::size_t n = columns.empty() ? 0 : columns[0].size();
  for (std::size_t i = 0; i < n + (close_loop && n ? 1 : 0); ++i) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (c) text += ' ';
      text += Num(columns[c][i % n]);
    }
    text += "\n";
    if (block_rows > 0 && (i + 1) % block_rows == 0) text += "\n";
  }
  std::string err;
  if (!WriteFileAtomic(dir_ + "/" + name, text, &err)) failed_ = err;
  return name;
}

void ScriptBuilder::Terminal(int w, int h, const std::string& output, PlotFormat format) {
  s_ << "reset\n";
  if (format == PlotFormat::kPng) {
    s_ << "set terminal pngcairo size " << w << "," << h << " font 'Helvetica," << o_.font_pt
       << "' linewidth 1 background rgb 'white' noenhanced\n";
  } else {
    s_ << "set terminal svg size " << w << "," << h << " fixed font 'Helvetica," << o_.font_pt
       << "' linewidth 1 background rgb 'white' noenhanced\n";
  }
  s_ << "set output " << Q(output) << "\n"
     << "set grid xtics ytics lc rgb '#d9d9d9' lw 1 dt 1\n"
     << "set border lw 1.2\nset tics out nomirror\nset mxtics 2\nset mytics 2\n";
}

bool GnuplotJob::Start(const PlotOptions& options, std::string* error) {
  if (!FindGnuplot(options.gnuplot, &gnuplot, error)) return false;
  if (tmp.path().empty()) {
    if (error) *error = "cannot create a temporary folder for gnuplot: " + std::string(std::strerror(errno));
    return false;
  }
  return true;
}

bool RunGnuplot(const std::string& gnuplot, const std::string& dir, const std::string& script_text,
                const std::string& what, std::vector<PlotFile>* figures, std::string* error) {
  const std::string script = "cd " + Q(dir) + "\n" + script_text;
  const std::string script_path = dir + "/plots.gp", log = dir + "/gnuplot.log";
  if (!WriteFileAtomic(script_path, script, error)) return false;
  std::string run_error;
  const int rc = RunProgram(gnuplot, {script_path}, log, &run_error);
  std::string log_text;
  ReadWholeFile(log, &log_text, nullptr);
  if (rc != 0) {
    if (log_text.size() > 2000) log_text = "..." + log_text.substr(log_text.size() - 2000);
    if (error) {
      *error = rc < 0 ? run_error
                      : gnuplot + " failed (exit " + std::to_string(rc) + ") drawing " + what + ":\n" + log_text;
    }
    return false;
  }
  for (PlotFile& f : *figures) {
    if (!ReadWholeFile(dir + "/" + f.name, &f.svg, error)) {
      if (error) *error = "gnuplot wrote no " + f.name + ": " + *error + "\n" + log_text;
      return false;
    }
  }
  return true;
}

}  // namespace report_internal
}  // namespace rubid
