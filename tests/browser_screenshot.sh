#!/bin/sh
# The report and the `rubid plot` figures in a real browser: headless Chromium screenshots each
# one and tests/png_nonblank.py fails on a blank picture (a figure that did not render, an SVG
# the browser refuses). Usage: browser_screenshot.sh RUBID [KEEP_DIR]
#   RUBID     the rubid program
#   KEEP_DIR  optional: keep the screenshots there (to look at them), else a temporary folder
# Exit 77 (ctest: skipped) when chromium or python3 is not installed.
set -eu
rubid=$1
here=$(cd "$(dirname "$0")" && pwd)
browser=""
for c in chromium chromium-browser google-chrome; do
  if command -v "$c" >/dev/null 2>&1; then browser=$(command -v "$c"); break; fi
done
if [ -z "$browser" ] || ! command -v python3 >/dev/null 2>&1; then
  echo "skipped: no chromium (apt-get install chromium) or no python3"
  exit 77
fi
work=$(mktemp -d "${TMPDIR:-/tmp}/rubid_browser_XXXXXX")
trap 'rm -rf "$work"' EXIT
out=${2:-$work/shots}
mkdir -p "$out"
cd "$work"

# Two small SYNTHETIC sweeps through the critical speed at 0.1 mm, and a quick fit of them.
common="synth --law piecewise --set Kc=2000k --set mu=0.1 --set db=20um --clearance 0.1mm --rate 40
        --bin-rpm 20 --samples-per-rev 32 --settle-revs 40 --rtol 1e-8"
"$rubid" $common --from 1450 --to 1800 --direction up --seed 3 --name up -o s.h5 >/dev/null 2>&1
"$rubid" $common --from 1800 --to 1450 --direction down --seed 4 --name down --append -o s.h5 >/dev/null 2>&1
cat > c.toml <<'TOML'
data = ["s.h5"]
laws = ["piecewise"]
free = ["e", "beta"]
starts = 1
[features.pp_x]
[features.pp_y]
[simulation]
settle_revs = 30
TOML
"$rubid" fit c.toml -o fit >/dev/null 2>fit.log || { cat fit.log; exit 1; }
"$rubid" plot s.h5 -o plots 2>/dev/null

for title in "Bode plot" "Polar plot" "Full-spectrum cascade" "Shaft centreline"; do
  grep -q "$title" fit/report.html || { echo "report.html has no $title figure"; exit 1; }
done

shot() {  # shot URL PNG WIDTH HEIGHT
  HOME="$work" timeout 120 "$browser" --headless --no-sandbox --disable-gpu --hide-scrollbars \
    --screenshot="$2" --window-size="$3,$4" "$1" >/dev/null 2>&1 || true
  [ -s "$2" ] || { echo "$browser wrote no screenshot of $1"; exit 1; }
}
shot "file://$work/fit/report.html" "$out/report.png" 1280 2400
for f in fit/plots/bode-1.svg fit/plots/polar-1.svg fit/plots/cascade-1.svg fit/plots/centreline-1.svg \
         plots/bode-1.svg plots/polar-1.svg plots/cascade-1.svg plots/centreline-1.svg; do
  [ -s "$f" ] || { echo "missing figure $f"; exit 1; }
  name=$(echo "$f" | tr '/' '_' | sed 's/\.svg$//')
  shot "file://$work/$f" "$out/$name.png" 1250 1150
done
# A study drawn (rubid report STUDY_DIR): a 3 x 2 map of cheap piecewise sweeps.
cat > map.toml <<'TOML'
kind = "sweep"
set = ["d=0.5mm", "e=36um"]
[speeds]
from_rpm = 1500
to_rpm = 1800
step_rpm = 100
settle_revs = 20
measure_revs = 8
samples_per_rev = 32
[[grid]]
name = "Kc"
values = ["500k", "1000k", "2000k"]
[[grid]]
name = "mu"
values = [0.0, 0.2]
TOML
"$rubid" study map.toml -o study -q >/dev/null 2>&1 || { echo "rubid study failed"; exit 1; }
"$rubid" report study >/dev/null 2>&1 || { echo "rubid report of the study failed"; exit 1; }
shot "file://$work/study/report.html" "$out/study_report.png" 1200 2400
shot "file://$work/study/plots/map-1.svg" "$out/study_map-1.png" 900 700

python3 "$here/png_nonblank.py" "$out"/*.png
