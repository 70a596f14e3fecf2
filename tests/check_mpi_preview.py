#!/usr/bin/env python3
"""`mpirun -np 2 drape run --preview` (ctest mpi_preview, docs/mpi.md): rank 0 draws the
preview from the gathered frames, so the images are those of `drape run --preview` on
the drifting pile (whose two runs agree bitwise: tests/mpi/test_rebalance.cpp).

usage: check_mpi_preview.py DRAPE MPIRUN"""
import os
import sys
import tempfile

from mpi_cli_helpers import Checks

checks = Checks(sys.argv[1], sys.argv[2])
check, run = checks.check, checks.run
scene = os.path.join(os.path.dirname(os.path.abspath(__file__)), "mpi", "drift_scene.json")

with tempfile.TemporaryDirectory() as tmp:
    one, two = os.path.join(tmp, "one"), os.path.join(tmp, "two")
    args = [scene, "--format", "none", "--preview", "--preview-size", "160x120", "--trails", "3", "--quiet"]
    r1 = run(args + ["--out", one])
    r2 = run(args + ["--out", two], ranks=2)
    check(r1.returncode == 0 and r2.returncode == 0, f"both runs succeed ({r1.stderr}{r2.stderr})")
    if r1.returncode == 0 and r2.returncode == 0:
        images = sorted(n for n in os.listdir(one) if n.endswith(".png"))
        check(len(images) == 8 and "preview.png" in images, f"7 frames and the contact sheet: {images}")
        check(images == sorted(n for n in os.listdir(two) if n.endswith(".png")), "the same image files")
        for n in images:
            with open(os.path.join(one, n), "rb") as a, open(os.path.join(two, n), "rb") as b:
                check(a.read() == b.read(), f"{n}: the same bytes")

checks.finish("mpi_preview")
