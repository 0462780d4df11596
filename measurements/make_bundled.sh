#!/usr/bin/env bash
# Regenerates the bundled SYNTHETIC measurements (see README.md beside this file).
# Usage: measurements/make_bundled.sh [path/to/rubid]   (default: build/rubid)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
rubid="${1:-$here/../build/rubid}"
truth=(--law piecewise --set Kc=2000k mu=0.1 e=36um beta=30deg db=20um)
common=(--from 1300 --to 2000 --rate 20 --sample-rate 2560 --noise 1um --bin-rpm 10)
for d in 0.1 0.5; do
  out="$here/rk4_synthetic_d${d}mm.h5"
  tmp="$out.tmp.h5"
  rm -f "$tmp"
  "$rubid" synth "${truth[@]}" "${common[@]}" --clearance ${d}mm --direction up \
    --seed 11 --name "d${d}mm_up" -o "$tmp"
  "$rubid" synth "${truth[@]}" "${common[@]}" --clearance ${d}mm --direction down \
    --seed 12 --name "d${d}mm_down" --append -o "$tmp"
  mv "$tmp" "$out"
done
