// rubid study: many independent tasks from a TOML file, on threads or over MPI ranks, results
// in task order in DIR/results.h5 and DIR/results.csv, resumable from DIR/checkpoint.
#include <glog/logging.h>

#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "commands.h"
#include "rubid/study/run.h"

namespace rubid::cli {
namespace {

struct StudyArgs {
  std::string file, out, engine = "auto";
  int threads = -1;  // not given: 2 on threads, 1 per rank under MPI (one rank per core)
  bool quiet = false;
};

// Exit codes: 0 every task ok, 1 bad input or a folder/checkpoint problem, 3 some tasks failed.
int RunStudyCommand(const StudyArgs& a) {
  auto fail = [](const std::string& msg) {
    std::cerr << "rubid study: error: " << msg << "\n";
    return 1;
  };
  const bool mpi = a.engine == "mpi" || (a.engine == "auto" && StudyMpiBuilt() && LaunchedByMpi());
  if (a.engine == "mpi" && !StudyMpiBuilt()) {
    return fail("--engine mpi: this rubid was built without MPI (configure with -DRUBID_MPI=ON; "
                "Debian: libopenmpi-dev)");
  }
  Study study;
  std::string why;
  if (!LoadStudy(a.file, &study, &why)) return fail(why);
  FLAGS_minloglevel = google::GLOG_FATAL;  // failed fit starts are in the results, not on stderr
  StudyRunOptions o;
  o.threads = a.threads >= 0 ? a.threads : mpi ? 1 : 2;
  o.progress = a.quiet ? nullptr : &std::cerr;
  StudyOutcome out;
  const bool ok = mpi ? RunStudyMpi(study, a.out, o, &out, &why) : RunStudyThreads(study, a.out, o, &out, &why);
  if (!ok) return fail(why);
  // An MPI worker rank exits 0 whatever its tasks did: mpirun aborts the whole job, rank 0
  // included, as soon as one rank exits non-zero, and rank 0 may still be writing the results.
  // Rank 0's exit code (mpirun's) says how many failed.
  if (out.results_h5.empty()) return 0;
  // One write per line: under mpirun, stderr of the ranks and mpirun's own messages interleave.
  std::ostringstream msg;
  if (out.resumed > 0) {
    msg << "rubid study: resumed from the checkpoint: " << out.resumed << " of " << out.total
        << " tasks were done before\n";
  }
  msg << "rubid study: " << out.total << " tasks ("
      << (mpi ? std::to_string(out.ranks) + " ranks" : std::to_string(o.threads) + " threads")
      << ") -> " << out.results_h5 << ", " << out.results_csv << "\n";
  if (out.failed > 0) {
    msg << "rubid study: " << out.failed << " of " << out.total
        << " tasks failed (their error is in the error column of " << out.results_csv << ")\n";
  }
  std::cerr << msg.str() << std::flush;
  return out.failed > 0 ? 3 : 0;
}

}  // namespace

void RegisterStudy(CLI::App& app) {
  auto a = std::make_shared<StudyArgs>();
  auto* cmd = app.add_subcommand(
      "study", "Run many independent tasks from a study file (sweeps over a parameter grid or "
               "Sobol design, fits of a folder of stores, synthetic records fitted) on threads, or over MPI ranks under "
               "mpirun/srun; results in task order in DIR/results.h5 and DIR/results.csv; a rerun "
               "resumes from DIR/checkpoint. Exit code 3: some tasks failed (docs/studies.md)");
  cmd->add_option("study", a->file, "study file (TOML, docs/studies.md)")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", a->out, "output folder (results.h5, results.csv, checkpoint)")->required();
  cmd->add_option("--threads", a->threads,
                  "worker threads (default 2); under MPI, rank 0's compute threads besides its "
                  "dispatcher (default 1; 0: dispatch only)")
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--engine", a->engine,
                  "auto (MPI when started by mpirun/srun and built with MPI), threads or mpi")
      ->check(CLI::IsMember({"auto", "threads", "mpi"}))->capture_default_str();
  cmd->add_flag("-q,--quiet", a->quiet, "no progress lines");
  cmd->callback([a] { ExitCode() = RunStudyCommand(*a); });
}

}  // namespace rubid::cli
