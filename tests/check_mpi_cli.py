#!/usr/bin/env python3
"""`mpirun -np 2 drape run` against `drape run` (ctest mpi_cli): the same frame files,
in id order, with the same numbers up to float64 rounding and the same contact counts;
the instability check stops both ranks with exit 3 and one message naming the particle;
a scene the decomposition cannot split is refused with exit 2.

usage: check_mpi_cli.py DRAPE MPIRUN"""
import csv
import json
import os
import sys
import tempfile

from mpi_cli_helpers import Checks

DRAPE, MPIRUN = sys.argv[1], sys.argv[2]

COLLISION = {
    "name": "collision", "backend": "cpu",
    "time": {"dt": 0.0005, "steps": 60, "output_every": 20},
    "particles": [
        {"lattice": {"min": [-0.4, 0.03, -0.05], "max": [-0.05, 0.2, 0.05], "spacing": 0.05, "jitter": 0.005,
                     "seed": 1}, "mass": 0.01, "radius": 0.024, "velocity": [4, 0, 0]},
        {"lattice": {"min": [0.05, 0.03, -0.05], "max": [0.4, 0.2, 0.05], "spacing": 0.05, "jitter": 0.005,
                     "seed": 2}, "mass": 0.02, "radius": 0.02, "velocity": [-4, 0, 0]}],
    "planes": [{"point": [0, 0, 0], "normal": [0, 1, 0], "restitution": 0.3, "friction": 0.2}],
    "contacts": {"model": "dem", "stiffness": 2000, "damping": 0.5, "friction": 0.2},
}
RUNAWAY = {
    "time": {"dt": 0.001, "steps": 5}, "backend": "cpu",
    "particles": [{"positions": [[-1, 0, 0], [-0.5, 0, 0], [0.5, 0, 0]], "mass": 1, "radius": 0.1},
                  {"positions": [[1, 0, 0]], "velocities": [[1e12, 0, 0]], "mass": 1, "radius": 0.1}],
    "contacts": {"model": "dem"},
}
SPRING = {
    "time": {"dt": 0.001, "steps": 5},
    "particles": [{"positions": [[0, 0, 0], [1, 0, 0]], "mass": 1, "radius": 0.1}],
    "springs": [{"a": 0, "b": 1, "stiffness": 10}],
}

checks = Checks(DRAPE, MPIRUN)
check, run = checks.check, checks.run


with tempfile.TemporaryDirectory() as tmp:
    def scene(name, body):
        path = os.path.join(tmp, name + ".json")
        with open(path, "w") as f:
            json.dump(body, f)
        return path

    collision = scene("collision", COLLISION)
    for fmt in ("csv",):  # the frame writer is the single-process one: one format shows the gather
        one, two = os.path.join(tmp, "one_" + fmt), os.path.join(tmp, "two_" + fmt)
        r1 = run([collision, "--out", one, "--format", fmt, "--quiet"])
        r2 = run([collision, "--out", two, "--format", fmt, "--quiet"], ranks=2)
        check(r1.returncode == 0 and r2.returncode == 0, f"{fmt}: both runs succeed ({r1.stderr}{r2.stderr})")
        if r1.returncode or r2.returncode:
            continue
        names1, names2 = sorted(os.listdir(one)), sorted(os.listdir(two))
        check(names1 == names2, f"{fmt}: the same files ({names1} vs {names2})")
        check(len([n for n in names1 if n.startswith("frame_")]) == 4, f"{fmt}: 4 frames")
        worst = 0.0
        for n in names1:
            if not n.endswith(".csv"):
                continue
            a = list(csv.reader(open(os.path.join(one, n))))
            b = list(csv.reader(open(os.path.join(two, n))))
            check(a[0] == b[0] and [r[0] for r in a] == [r[0] for r in b], f"{n}: same header and ids in order")
            for ra, rb in zip(a[1:], b[1:]):
                worst = max([worst] + [abs(float(x) - float(y)) for x, y in zip(ra[1:], rb[1:])])
        check(worst < 1e-9, f"csv: positions and velocities agree to float64 rounding (worst {worst:g})")
        s1 = json.load(open(os.path.join(one, "stats.json")))["frames"]
        s2 = json.load(open(os.path.join(two, "stats.json")))["frames"]
        c1, c2 = [f["contacts"] for f in s1], [f["contacts"] for f in s2]
        check(c1 == c2 and max(c1) > 0, f"contact counts per frame {c1} vs {c2}")

    r = run([scene("runaway", RUNAWAY), "--out", os.path.join(tmp, "runaway"), "--quiet"], ranks=2)
    check(r.returncode == 3, f"runaway: exit 3, got {r.returncode} ({r.stderr})")
    check(r.stderr.count("particle 3 went farther") == 1, f"runaway: one message naming particle 3: {r.stderr!r}")

    r = run([scene("spring", SPRING), "--out", os.path.join(tmp, "spring"), "--quiet"], ranks=2)
    check(r.returncode == 2, f"spring: exit 2, got {r.returncode}")
    check(r.stderr.count("springs:") == 1, f"spring: one message naming the key: {r.stderr!r}")
    check(not os.path.exists(os.path.join(tmp, "spring")), "spring: no output folder")
    # (--preview, --video, --surface are refused the same way, exit 2: cli/mpi_run.cpp;
    # not run here, since each failing mpirun costs a second of teardown.)

checks.finish("mpi_cli")
