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

# A worker rank killed with SIGKILL: Open MPI 4.1 (no ULFM) aborts the whole job; the same
# command again resumes from the checkpoint and ends with the bytes of the one-thread run.
# Hunt-Crossley contact is integrated numerically: ~0.1 s a task, time to kill in the middle.
sed -e 's/^kind = "sweep"/kind = "sweep"\nlaw = "hunt-crossley"/' -e 's/"Kc"/"Kh"/' \
    -e 's/"500k", "2000k", "5000k"/"7e10", "3e10", "1e10", "5e9", "6e10", "4e10", "2e10", "8e9"/' -e 's/step_rpm = 50/step_rpm = 10/' s.toml > hc.toml
"$RUBID" study hc.toml -o hc_one --threads 1 2> hc_one.err
mpirun --oversubscribe -np 3 "$RUBID" study hc.toml -o hc_mpi --threads 0 > hc_kill.out 2> hc_kill.err &
launcher=$!
victim=""
i=0
while [ $i -lt 400 ]; do
  if [ -z "$victim" ]; then
    for p in $(pgrep -P $launcher); do
      grep -qz '^OMPI_COMM_WORLD_RANK=1$' /proc/$p/environ 2>/dev/null && victim=$p
    done
  fi
  n=$( (wc -l < hc_mpi/checkpoint) 2>/dev/null || echo 0)
  [ -n "$victim" ] && [ "$n" -ge 4 ] && break
  sleep 0.05
  i=$((i + 1))
done
if [ -z "$victim" ]; then
  echo "kill: rank 1 not found"; fail=1
else
  echo "killing rank 1 (pid $victim) at $n journal lines"
  kill -9 $victim
  wait $launcher
  killed_rc=$?
  [ $killed_rc -ne 0 ] || { echo "kill: mpirun exited 0 after a rank died"; fail=1; }
  done_before=$(($(wc -l < hc_mpi/checkpoint) - 1))
  [ -f hc_mpi/results.h5 ] && { echo "kill: results written by an aborted job"; fail=1; }
  mpirun --oversubscribe -np 3 "$RUBID" study hc.toml -o hc_mpi --threads 0 > hc_again.out 2> hc_again.err
  rc=$?
  [ $rc -eq 3 ] || { echo "rerun after kill: exit $rc, expected 3"; cat hc_again.err; fail=1; }
  grep -q "resumed from the checkpoint: $done_before of 32" hc_again.err ||
    { echo "rerun after kill: did not resume $done_before tasks"; cat hc_again.err; fail=1; }
  for f in results.h5 results.csv; do
    cmp hc_one/$f hc_mpi/$f || { echo "rerun after kill: $f differs from one thread"; fail=1; }
  done
  echo "rank 1 killed after $done_before tasks: the job aborted (mpirun exit $killed_rc); the rerun resumed"
fi
[ $fail -eq 0 ] && echo "1 thread, 3 ranks (rank 0 dispatching only, and computing), a killed rank: same bytes"
exit $fail
