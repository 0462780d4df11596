#!/bin/sh
# Issue 14's speed goal: three laws (piecewise, rebound, Hunt-Crossley) fitted with fits/rk4.toml's
# settings to two DAQ-like records (SYNTHETIC, made here by rubid synth): 1100 <-> 2100 rpm at
# 20 rpm/s, 4096 Hz, 0.5 um noise, TTL keyphasor, each from rest with a 4 s dwell; d 0.1 mm,
# db 20 um, piecewise K_c 2000k, mu 0.1. Prints the wall and CPU time of each of REPEAT fits
# (default 1), the load average before it, and the estimates of the best law.
# Usage: bench/fit_daq_3laws.sh BUILD_DIR [REPEAT]
set -eu
B=$(cd "$1" && pwd)
REPEAT=${2:-1}
T=$(mktemp -d /tmp/rubid_3laws.XXXXXX)
trap 'rm -rf "$T"' EXIT
rec="--set Kc=2000k --set mu=0.1 --set db=20um --clearance 0.1mm --from 1100 --to 2100 --rate 20
     --sample-rate 4096 --noise 0.5um --keyphasor ttl --start rest --dwell 4s"
"$B/rubid" synth $rec --direction up --seed 1 --name up -o "$T/up.h5" > /dev/null
"$B/rubid" synth $rec --direction down --seed 2 --name down -o "$T/down.h5" > /dev/null
i=0
while [ $i -lt "$REPEAT" ]; do
  rm -rf "$T/fit"
  load=$(cut -d' ' -f1 /proc/loadavg)
  /usr/bin/time -f "%e %U %S" -o "$T/time" "$B/rubid" fit --data "$T/up.h5" "$T/down.h5" \
    --laws piecewise,rebound,hunt-crossley --no-report -q -o "$T/fit" > /dev/null
  awk -v l="$load" -v n=$((i + 1)) '{printf "fit %d: wall %s s, cpu %.1f s (load %s)\n", n, $1, $2 + $3, l}' "$T/time"
  i=$((i + 1))
done
python3 - "$T/fit/result.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
for m in r["models"]:
    p = m["parameters"]
    free = {k: v["value"] for k, v in p.items() if v.get("free")}
    print(f'{m["law"]:>14}: cost {m["cost"]:.2f}, weighted rms {m["rms"]:.3f}, ' +
          ", ".join(f"{k} {v:.4g}" for k, v in free.items()))
PY
