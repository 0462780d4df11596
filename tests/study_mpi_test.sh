#!/bin/sh
# rubid study under `mpirun --oversubscribe -np 3` gives the bytes of a one-thread run, with
# rank 0 dispatching only (--threads 0: the two workers compute every task) and with rank 0
# computing too; a study with failing tasks (mu = 20 is outside the model) exits 3 everywhere.
# Usage: study_mpi_test.sh RUBID. Exit 77 (skipped) where mpirun is missing.
set -u
RUBID=$1
command -v mpirun >/dev/null 2>&1 || { echo "mpirun not found: skipped"; exit 77; }
dir=$(mktemp -d /tmp/rubid_study_mpi.XXXXXX)
trap 'rm -rf "$dir"' EXIT
cd "$dir" || exit 1
cat > s.toml <<'TOML'
kind = "sweep"
[speeds]
from_rpm = 1400
to_rpm = 1900
step_rpm = 50
direction = "both"
settle_revs = 20
measure_revs = 12
samples_per_rev = 32
[[grid]]
name = "Kc"
values = ["500k", "2000k", "5000k"]
[[grid]]
name = "mu"
values = [0.0, 20.0, 0.1, 0.3]
TOML
fail=0
"$RUBID" study s.toml -o one --threads 1 2> one.err
rc=$?
[ $rc -eq 3 ] || { echo "threads: exit $rc, expected 3"; cat one.err; fail=1; }
grep -q "3 of 12 tasks failed" one.err || { echo "threads: no failure count"; cat one.err; fail=1; }
for t in 0 1; do
  mpirun --oversubscribe -np 3 "$RUBID" study s.toml -o mpi$t --threads $t > mpi$t.out 2> mpi$t.err
  rc=$?
  [ $rc -eq 3 ] || { echo "mpirun --threads $t: exit $rc, expected 3"; cat mpi$t.err; fail=1; }
  grep -q "(3 ranks)" mpi$t.err || { echo "mpirun --threads $t: not 3 ranks"; cat mpi$t.err; fail=1; }
  for f in results.h5 results.csv; do
    cmp one/$f mpi$t/$f || { echo "mpirun --threads $t: $f differs from one thread"; fail=1; }
  done
done
[ $fail -eq 0 ] && echo "1 thread, 3 ranks (rank 0 dispatching only, and computing): same bytes"
exit $fail
