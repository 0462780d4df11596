#!/bin/sh
# Scaling of rubid study on this machine (docs/studies.md): the 64 sweeps of
# studies/scaling_64.toml (or another study) on 1 and 2 threads, and on 1 and 2 MPI ranks (rank 0 computing on one
# thread; with 2 ranks one worker beside it) and 3 ranks (rank 0 dispatching only, 2 workers).
# Each configuration REPEAT times (default 3), the shortest wall time kept; the load average
# before each run and the CPU time (user + sys, all processes) are printed (the machine is shared).
# Usage: bench/study_scaling.sh BUILD_DIR [REPEAT [STUDY]]
#   STUDY default studies/scaling_64.toml; bench/study_fits_8.toml: 8 fits of synthetic records.
set -eu
B=$(cd "$1" && pwd)
REPEAT=${2:-3}
S=${3:-$(cd "$(dirname "$0")/.." && pwd)/studies/scaling_64.toml}
S=$(cd "$(dirname "$S")" && pwd)/$(basename "$S")
T=$(mktemp -d /tmp/rubid_scaling.XXXXXX)
trap 'rm -rf "$T"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
run() {  # name command...
  name=$1; shift
  best=""
  i=0
  while [ $i -lt "$REPEAT" ]; do
    rm -rf "$T/out"
    load=$(cut -d' ' -f1 /proc/loadavg)
    /usr/bin/time -f "%e %U %S" -o "$T/time" "$@" -o "$T/out" -q > /dev/null 2>&1 || true
    w=$(cut -d' ' -f1 "$T/time")
    cpu=$(awk '{print $2 + $3}' "$T/time")
    echo "  $name run $((i + 1)): wall ${w} s, cpu ${cpu} s (load $load)"
    if [ -z "$best" ] || [ "$(echo "$w < $best" | bc)" = 1 ]; then best=$w; fi
    [ -f "$T/ref.h5" ] || cp "$T/out/results.h5" "$T/ref.h5"
    cmp -s "$T/ref.h5" "$T/out/results.h5" || echo "  $name: results.h5 differs"
    i=$((i + 1))
  done
  echo "$name: best ${best} s"
}
run "threads=1" "$B/rubid" study "$S" --threads 1
run "threads=2" "$B/rubid" study "$S" --threads 2
if command -v mpirun > /dev/null && "$B/rubid" study --help | grep -q engine; then
  run "mpirun -np 1 (rank 0 computes)" mpirun --oversubscribe -np 1 "$B/rubid" study "$S" --threads 1
  run "mpirun -np 2 (rank 0 computes + 1 worker)" mpirun --oversubscribe -np 2 "$B/rubid" study "$S" --threads 1
  run "mpirun -np 3 (rank 0 dispatches, 2 workers)" mpirun --oversubscribe -np 3 "$B/rubid" study "$S" --threads 0
fi
