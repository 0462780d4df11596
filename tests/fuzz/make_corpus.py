#!/usr/bin/env python3
"""Regenerates the seed corpus in tests/fuzz/corpus/ (small valid and broken examples).

    python3 tests/fuzz/make_corpus.py BUILD/rubid

The CSV and unit seeds are written here; the store seeds are made by the given rubid program
(`rubid sweep -o *.h5`, `rubid import`) and then damaged in known ways.
"""
import math
import os
import random
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "corpus")


def record(revs=8, spr=48, rpm=1500.0, rate=0.0, sep=",", header=None, speed_channel=False,
           seed=1):
    """A small synthetic gap-sensor record: 1X sinusoids, a keyphasor notch or a speed column."""
    rng = random.Random(seed)
    header = header or (["time_s", "x_um", "y_um", "speed_rpm" if speed_channel else "keyphasor_V"])
    lines = [sep.join(header)]
    fs = spr * rpm / 60.0
    theta, t = -0.3, 0.0
    n = int(revs * spr)
    for i in range(n):
        t = i / fs
        w = (rpm + rate * t) / 60.0
        theta = 2 * math.pi * (w * t - 0.15)
        x = 50 * math.cos(theta - 0.7) + rng.gauss(0, 0.3)
        y = 30 * math.cos(theta - 2.0) + rng.gauss(0, 0.3)
        f = (theta / (2 * math.pi)) % 1.0
        ref = (rpm + rate * t) if speed_channel else (-10.0 if f < 0.1 else 0.0) + rng.gauss(0, 0.05)
        lines.append(sep.join(["%.6f" % t, "%.4f" % x, "%.4f" % y, "%.3f" % ref]))
    return "\n".join(lines) + "\n"


def write(kind, name, data):
    os.makedirs(os.path.join(CORPUS, kind), exist_ok=True)
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(CORPUS, kind, name), mode) as f:
        f.write(data)


def csv_seeds():
    good = record()
    write("csv", "valid_keyphasor.csv", good)
    write("csv", "valid_speed_rpm.csv", record(speed_channel=True))
    write("csv", "valid_semicolon_mm.csv",
          record(sep=";", header=["time_s", "x_mm", "y_mm", "keyphasor_V"]).replace("\n", "\r\n"))
    # Columns reordered, tab-separated, an extra column, a BOM, comments and blank lines.
    rows = [r.split(",") for r in record(revs=6, header=["time_s", "x_um", "y_mil", "keyphasor_V"]).splitlines()]
    tab = ["\t".join([r[3], r[0], r[2], r[1], "gain" if i == 0 else "1"]) for i, r in enumerate(rows)]
    write("csv", "valid_bom_comments_tab.csv", "\ufeff# exported by a DAQ\n\n" + "\n".join(tab) + "\n")
    write("csv", "valid_runup.csv", record(revs=12, rate=400.0))
    rows = good.splitlines()
    write("csv", "broken_ragged.csv", "\n".join(rows[:20] + ["0.1,2"] + rows[20:40]) + "\n")
    write("csv", "broken_nan.csv", "\n".join(rows[:10] + ["0.0126,nan,1,0"]) + "\n")
    write("csv", "broken_time_back.csv", "\n".join(rows[:10] + [rows[5]]) + "\n")
    write("csv", "broken_no_unit.csv", "time_s,x,y,keyphasor_V\n0,1,2,3\n")
    write("csv", "broken_unknown_unit.csv", "time_s,x_in,y_in,keyphasor_V\n0,1,2,3\n")
    write("csv", "broken_header_only.csv", "time_s,x_um,y_um,keyphasor_V\n")
    write("csv", "broken_empty.csv", "")
    write("csv", "broken_repeat_column.csv", "time_s,x_um,x_um,y_um,speed_rpm\n0,1,1,2,100\n")
    write("csv", "broken_flat_keyphasor.csv",
          "\n".join(["time_s,x_um,y_um,keyphasor_V"] + ["%g,1,2,0" % (i / 1000) for i in range(200)]) + "\n")
    write("csv", "broken_huge.csv", "time_s,x_m,y_m,speed_rpm\n0,1e308,1e308,1\n1,1e400,0,70000\n")


def unit_seeds():
    seeds = ["d=0.1mm", "e=36um", "e=36 \u00b5m", "Kc=2000k", "k=35N/mm", "beta=30deg", "beta=30\u00b0",
             "m=1250g", "c=8.5N.s/m", "mu=0.1", "nu=1.5", "Kh=7e10", "hc_alpha=0.5",
             "db=2mil", "Rs=5mm", "d=1600rpm", "Kc=-1e400", "e=+1e-6m", "zeta=1", "d=", "=0.1mm",
             "1600", "25Hz", "0.5ms", "nan", "inf", "1e-320mm", "rebound_friction=1", "d=0x10mm"]
    for i, s in enumerate(seeds):
        write("units", "seed_%02d" % i, s.encode("utf-8"))


def store_seeds(rubid):
    with tempfile.TemporaryDirectory() as tmp:
        sim = os.path.join(tmp, "sim.h5")
        subprocess.run([rubid, "sweep", "--set", "d=0.5mm", "--from", "1500", "--to", "1600",
                        "--step", "50", "--settle-revs", "6", "--measure-revs", "6", "-o", sim],
                       check=True, capture_output=True)
        csv = os.path.join(tmp, "rec.csv")
        with open(csv, "w") as f:
            f.write(record(revs=10, spr=32))
        meas = os.path.join(tmp, "meas.h5")
        subprocess.run([rubid, "import", csv, "--clearance", "0.1mm", "--direction", "up",
                        "--samples-per-rev", "16", "-o", meas], check=True, capture_output=True)
        for name, path in (("valid_simulated.h5", sim), ("valid_measured_raw.h5", meas)):
            data = open(path, "rb").read()
            write("store", name, data)
        data = open(meas, "rb").read()
        write("store", "broken_truncated_half.h5", data[: len(data) // 2])
        write("store", "broken_truncated_superblock.h5", data[:40])
        flipped = bytearray(data)
        for pos in range(200, len(flipped), 997):
            flipped[pos] ^= 0x5A
        write("store", "broken_bytes_flipped.h5", bytes(flipped))
        write("store", "broken_other_format.h5",
              data.replace(b"rubid-measurements", b"other-measurements"))
        write("store", "broken_not_hdf5.h5", b"time_s,x_um,y_um,keyphasor_V\n0,1,2,3\n")


if __name__ == "__main__":
    csv_seeds()
    unit_seeds()
    if len(sys.argv) > 1:
        store_seeds(sys.argv[1])
