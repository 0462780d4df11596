#!/usr/bin/env python3
"""Checks that screenshots are not blank: python3 png_nonblank.py FILE.png [...].

A pure-Python PNG reader (zlib and the five row filters; 8-bit RGB/RGBA/grey, not interlaced),
so that the check needs nothing beyond python3. A picture passes when at least MIN_INK of its
pixels are dark (text, axes, curves: every channel below 160) and it is not one flat colour.
Prints one line per file; exit status 1 when any file fails.
"""
import struct
import sys
import zlib

MIN_INK = 0.002  # fraction of dark pixels; an empty white page has 0, a figure ~1-5 %


def read_png(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    pos, idat, head = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            head = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    w, h, depth, colour, _, _, interlace = head
    channels = {0: 1, 2: 3, 4: 2, 6: 4}.get(colour)
    if depth != 8 or channels is None or interlace:
        raise ValueError("unsupported PNG (depth %d, colour type %d)" % (depth, colour))
    raw, stride = zlib.decompress(idat), w * channels
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b, c = prev[i], prev[i - channels] if i >= channels else 0
            if f == 1: line[i] = (line[i] + a) & 255
            elif f == 2: line[i] = (line[i] + b) & 255
            elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, channels, rows


def check(path):
    w, h, ch, rows = read_png(path)
    colour_channels = min(ch, 3)
    dark, colours = 0, set()
    for line in rows:
        for x in range(0, w * ch, ch):
            px = tuple(line[x:x + colour_channels])
            if max(px) < 160:
                dark += 1
            if len(colours) < 3:
                colours.add(px)
    ink = dark / float(w * h)
    ok = ink >= MIN_INK and len(colours) > 1
    print("%s: %dx%d, %.2f %% dark pixels: %s" % (path, w, h, 100 * ink, "ok" if ok else "BLANK"))
    return ok


if __name__ == "__main__":
    results = [check(p) for p in sys.argv[1:]]
    sys.exit(0 if results and all(results) else 1)
