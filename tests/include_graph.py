#!/usr/bin/env python3
"""The include graph follows the pipeline, and the public headers stay light.

1. A file of stage S includes rubid/<T>/... only for T at or before S in
   util -> measurements -> features -> model -> simulate -> bifurcation -> fit -> rank -> report ->
   study -> cli.
2. No header under include/ includes an internal (a header of src/).
3. No public header that is not itself an implementation (*_impl.h) reaches the integrator
   (rubid/simulate/integrator_impl.h) through its includes: the library ships the double
   instantiations, and only files that need another scalar parse the integrator.

Usage: include_graph.py SOURCE_DIR. Prints every violation; exit 1 if any.
"""
import os
import re
import sys

STAGES = ["util", "measurements", "features", "model", "simulate", "bifurcation", "fit", "rank", "report", "study", "cli"]
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def includes(path):
    with open(path, encoding="utf-8") as f:
        return [m.group(1) for m in map(INCLUDE.match, f) if m]


def stage_of(rel):
    parts = rel.split("/")
    if parts[0] == "include" and len(parts) > 2:
        return parts[2]
    if parts[0] == "src" and len(parts) > 1:
        return parts[1]
    return None


def main(root):
    files = []
    for top in ("include", "src"):
        for d, _, names in os.walk(os.path.join(root, top)):
            files += [os.path.relpath(os.path.join(d, n), root) for n in names
                      if n.endswith((".h", ".cpp", ".hpp"))]
    graph = {f: includes(os.path.join(root, f)) for f in files}
    bad = []
    for f, incs in sorted(graph.items()):
        s = stage_of(f)
        for inc in incs:
            m = re.match(r"rubid/([a-z_]+)/", inc)
            if s in STAGES and m and m.group(1) in STAGES and \
                    STAGES.index(m.group(1)) > STAGES.index(s):
                bad.append(f"{f}: includes {inc}, a later stage ({m.group(1)} after {s})")
            if f.startswith("include/") and not inc.startswith("rubid/"):
                if os.path.exists(os.path.join(root, "src", inc)):
                    bad.append(f"{f}: a public header includes the internal src/{inc}")

    def reaches(f, target, seen):
        for inc in graph.get(f, []):
            g = "include/" + inc
            if inc == target:
                return True
            if g in graph and g not in seen:
                seen.add(g)
                if reaches(g, target, seen):
                    return True
        return False

    for f in sorted(graph):
        if f.startswith("include/") and not f.endswith("_impl.h") and \
                reaches(f, "rubid/simulate/integrator_impl.h", set()):
            bad.append(f"{f}: reaches rubid/simulate/integrator_impl.h (the integrator) through its includes")
    for b in bad:
        print(b)
    print(f"{len(files)} files, {sum(map(len, graph.values()))} includes, {len(bad)} violations")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "."))
