#!/usr/bin/env python3
"""Checkpoints of `mpirun -np 2 drape run` (ctest mpi_checkpoint, docs/mpi.md): one file a
rank plus a manifest; a write that fails on one rank stops both and leaves the last
complete set and its manifest as they were; the run resumed from it writes the same
bytes as the uninterrupted run; resuming on another rank count, or as one process, is
refused with exit 2 and the fix.

usage: check_mpi_checkpoint.py DRAPE MPIRUN"""
import json
import os
import sys
import tempfile

from mpi_cli_helpers import Checks

checks = Checks(sys.argv[1], sys.argv[2])
check, run = checks.check, checks.run

# The pile drifting over the cut of tests/mpi/test_rebalance.cpp, with Verlet: the boxes
# get re-cut, so a checkpoint must hold the partition, not the scene's initial one.
DRIFT = json.load(open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "mpi", "drift_scene.json")))
DRIFT["time"]["integrator"] = "verlet"


def files(d):
    return sorted(os.listdir(d))


def read(path):
    with open(path, "rb") as f:
        return f.read()


def records(d):
    """stats.json's frame records without their timings."""
    frames = json.load(open(os.path.join(d, "stats.json")))["frames"]
    for f in frames:
        f.pop("stage_seconds")
    return frames


with tempfile.TemporaryDirectory() as tmp:
    scene = os.path.join(tmp, "drift.json")
    with open(scene, "w") as f:
        json.dump(DRIFT, f)
    args = [scene, "--format", "csv", "--checkpoint-every", "50", "--quiet"]

    # The uninterrupted run: checkpoints at steps 50 and 100; the set of 100 is kept.
    full = os.path.join(tmp, "full")
    r = run(args + ["--out", full], ranks=2)
    check(r.returncode == 0, f"full run: exit 0 ({r.stderr})")
    ckpts = [n for n in files(full) if n.startswith("checkpoint")]
    check(ckpts == ["checkpoint.rank0.step100.bin", "checkpoint.rank1.step100.bin", "checkpoint.ranks.json"],
          f"one file a rank and the manifest, the older set removed: {ckpts}")
    check(json.load(open(os.path.join(full, "checkpoint.ranks.json")))["ranks"] == 2, "the manifest names 2 ranks")

    # The same run where rank 1 cannot write its step-100 file (a folder of that name is
    # in the way): both ranks stop, and the step-50 set and its manifest stay intact.
    cut = os.path.join(tmp, "cut")
    blocker = os.path.join(cut, "checkpoint.rank1.step100.bin")
    os.makedirs(os.path.join(blocker, "in_the_way"))
    r = run(args + ["--out", cut], ranks=2)
    check(r.returncode == 1, f"failed checkpoint write: exit 1 on every rank, got {r.returncode} ({r.stderr})")
    check(r.stderr.count("drape: error:") == 1 and "checkpoint.rank1.step100.bin" in r.stderr,
          f"one message naming the file: {r.stderr!r}")
    manifest = json.load(open(os.path.join(cut, "checkpoint.ranks.json")))
    check(manifest["step"] == 50, f"the manifest still names step 50: {manifest}")
    for rank in (0, 1):
        check(os.path.isfile(os.path.join(cut, f"checkpoint.rank{rank}.step50.bin")), f"rank {rank}'s step-50 file kept")
    check(not any(".tmp-" in n for n in files(cut)), f"no temp file left: {files(cut)}")

    # Resumed from step 50 (once the folder is out of the way): the bytes of the full run.
    os.rmdir(os.path.join(blocker, "in_the_way"))
    os.rmdir(blocker)
    r = run(["--resume", cut], ranks=2)
    check(r.returncode == 0, f"resume: exit 0 ({r.stderr})")
    frames = [n for n in files(full) if n.startswith("frame")]
    check(len(frames) == 7 and frames == [n for n in files(cut) if n.startswith("frame")], f"the same frames: {frames}")
    for n in frames:
        check(read(os.path.join(full, n)) == read(os.path.join(cut, n)), f"{n}: the same bytes after the resume")
    check(records(full) == records(cut), "stats.json: the same records (timings aside)")
    decomposition = records(cut)[-1]["decomposition"]
    check(decomposition["rebalances"] >= 1, f"the boxes were re-cut: {decomposition}")

    # Another rank count, or one process: refused with the fix, nothing written.
    before = {n: read(os.path.join(full, n)) for n in files(full)}
    r = run(["--resume", full], ranks=3)
    check(r.returncode == 2, f"3 ranks: exit 2, got {r.returncode}")
    check(r.stderr.count("over 2 MPI ranks and this one has 3") == 1, f"3 ranks: one message: {r.stderr!r}")
    r = run(["--resume", full])
    check(r.returncode == 2 and "mpirun -np 2 drape run --resume" in r.stderr, f"one process: exit 2 ({r.stderr!r})")
    check(before == {n: read(os.path.join(full, n)) for n in files(full)}, "refused resumes leave the folder as it was")

    # And the other way round: a single-process checkpoint resumed under mpirun.
    single = os.path.join(tmp, "single")
    r = run(args + ["--out", single])
    check(r.returncode == 0 and os.path.isfile(os.path.join(single, "checkpoint.bin")), f"one process: {r.stderr}")
    r = run(["--resume", single], ranks=2)
    check(r.returncode == 2 and r.stderr.count("resume it without mpirun") == 1,
          f"mpirun on a single-process checkpoint: exit 2, one message ({r.returncode}, {r.stderr!r})")

checks.finish("mpi_checkpoint")
