#!/bin/sh
# rubid writing to /dev/null, /dev/full and /dev/stdout (issue 15), safely: inside a private mount
# namespace (unshare -m) whose /dev is a fresh tmpfs with its own device nodes (mknod), so that a
# regression that renames over the device replaces only that node, never the machine's /dev/null.
# Usage: private_dev_test.sh RUBID. Exit 77 (ctest: skipped) where unshare, mount or mknod is not
# permitted (not root, a container without CAP_SYS_ADMIN).
RUBID=$1
[ -x "$RUBID" ] || { echo "usage: $0 RUBID"; exit 2; }
command -v unshare >/dev/null 2>&1 || { echo "no unshare: skipped"; exit 77; }
unshare -m --propagation private true 2>/dev/null || { echo "unshare -m not permitted: skipped"; exit 77; }
WORK=$(mktemp -d) || exit 2
trap 'rm -rf "$WORK"' EXIT
unshare -m --propagation private sh -s "$RUBID" "$WORK" <<'INNER'
RUBID=$1 WORK=$2
fail() { echo "FAIL: $*"; exit 1; }
# No redirection to /dev/null until its node is made: the shell would create a regular file.
mount -t tmpfs -o mode=755 rubid-test-dev /dev 2>"$WORK/mount" || { echo "mount not permitted: skipped"; exit 77; }
mknod -m 666 /dev/null c 1 3 2>"$WORK/mknod" || { echo "mknod not permitted: skipped"; exit 77; }
mknod -m 666 /dev/full c 1 7 || exit 77
ln -s /proc/self/fd/1 /dev/stdout
SIM="simulate --revs 3 --samples-per-rev 16"

"$RUBID" $SIM -o /dev/null 2>"$WORK/err" || fail "simulate -o /dev/null exited $?: $(cat "$WORK/err")"
[ -c /dev/null ] || fail "/dev/null is no longer a character device: $(ls -l /dev/null)"
[ -z "$(ls -A /dev | grep -v '^null$\|^full$\|^stdout$')" ] || fail "files left in /dev: $(ls -A /dev)"

"$RUBID" synth --clearance 0.1mm --from 1500 --to 1600 --rate 100 --samples-per-rev 32 \
  --settle-revs 10 --rtol 1e-6 -o /dev/null >"$WORK/log" 2>&1 || fail "synth -o /dev/null: $(cat "$WORK/log")"
[ -c /dev/null ] || fail "synth replaced /dev/null: $(ls -l /dev/null)"

if "$RUBID" $SIM -o /dev/full 2>"$WORK/err"; then fail "simulate -o /dev/full succeeded"; fi
grep -q "No space left" "$WORK/err" || fail "no clear message for /dev/full: $(cat "$WORK/err")"
[ -c /dev/full ] || fail "/dev/full is no longer a character device"

"$RUBID" $SIM -o /dev/stdout >"$WORK/out.csv" 2>"$WORK/err" || fail "-o /dev/stdout: $(cat "$WORK/err")"
[ -L /dev/stdout ] || fail "/dev/stdout is no longer a symbolic link: $(ls -l /dev/stdout)"
[ "$(head -n 1 "$WORK/out.csv")" = "time_s,theta_rad,x_um,y_um,vx_m_s,vy_m_s" ] ||
  fail "-o /dev/stdout did not reach standard output: $(head -c 200 "$WORK/out.csv")"
LINES=$("$RUBID" $SIM -o /dev/stdout 2>"$WORK/err" | wc -l)
[ "$LINES" -eq 50 ] || fail "-o /dev/stdout into a pipe gave $LINES lines, not 50"
[ -L /dev/stdout ] || fail "/dev/stdout replaced when writing into a pipe"
echo "ok: /dev/null and /dev/full still character devices, /dev/stdout still a link"
INNER
