#!/usr/bin/env python3
"""drape's cpu backend against LAMMPS (pair_style gran/hooke) on one DEM problem.

Writes the same jittered cubic lattice for both (radius 0.01 m, spacing 2.05 r, jitter
0.02 r, density 1000 kg/m^3, a floor and four side walls, k_n = 1e4 N/m, normal dashpot
c = 1 N s/m, which is LAMMPS's gamma_n = 2c/m, no friction, dt = 1e-4 s, gravity 9.81
along -y, skin 0.002 m), runs each program for a short and a long run and takes the
time a step as (t_long - t_short) / (long - short) of whole-process wall time, so that
start-up and reading the lattice cancel. Runs are interleaved (every configuration once
per round, rounds repeated) so that a busy machine hurts all of them alike; the minimum
and the median over rounds are reported.

LAMMPS is optional: the Debian package `lammps` (binary `lmp`, MPI through `mpirun`).
Without it only drape runs.

  bench/lammps/run_lattice.py --drape build/drape --sides 22 47 --out DIR
"""
import argparse
import json
import os
import platform
import random
import re
import resource
import shutil
import statistics
import subprocess
import sys
import time

R = 0.01
SPACING = 2.05 * R
JITTER = 0.02 * R
DENSITY = 1000.0
MASS = DENSITY * 4.0 / 3.0 * 3.141592653589793 * R ** 3
KN = 1e4
DAMP = 1.0
DT = 1e-4
SKIN = 0.002


def lattice(side, seed=1):
    rng = random.Random(seed)
    pts = []
    for k in range(side):
        for j in range(side):
            for i in range(side):
                pts.append(tuple(SPACING * (c + 0.5) + rng.uniform(-JITTER, JITTER) for c in (i, j, k)))
    return pts


def write_drape_scene(path, side, pts, steps, precision):
    w = SPACING * side
    scene = {
        "name": f"lammps_lattice_{side}",
        "time": {"dt": DT, "steps": steps, "output_every": steps, "integrator": "symplectic_euler"},
        "precision": precision,
        "particles": [{"positions": [list(p) for p in pts], "mass": MASS, "radius": R}],
        "planes": [
            {"point": [0, 0, 0], "normal": [0, 1, 0], "restitution": 0.3, "friction": 0.0},
            {"point": [0, 0, 0], "normal": [1, 0, 0], "restitution": 0.3, "friction": 0.0},
            {"point": [w, 0, 0], "normal": [-1, 0, 0], "restitution": 0.3, "friction": 0.0},
            {"point": [0, 0, 0], "normal": [0, 0, 1], "restitution": 0.3, "friction": 0.0},
            {"point": [0, 0, w], "normal": [0, 0, -1], "restitution": 0.3, "friction": 0.0},
        ],
        "contacts": {"model": "dem", "stiffness": KN, "damping": DAMP, "friction": 0.0,
                     "broad_phase": "grid", "skin": SKIN},
    }
    with open(path, "w") as f:
        json.dump(scene, f)


def write_lammps_inputs(dirname, side, pts):
    w = SPACING * side
    data = os.path.join(dirname, f"lattice_{side}.data")
    with open(data, "w") as f:
        f.write(f"drape lattice {side}^3\n\n{len(pts)} atoms\n1 atom types\n\n")
        f.write(f"0 {w!r} xlo xhi\n0 {w + 1.0!r} ylo yhi\n0 {w!r} zlo zhi\n\nAtoms # sphere\n\n")
        for n, p in enumerate(pts, 1):
            f.write(f"{n} 1 {2 * R!r} {DENSITY!r} {p[0]!r} {p[1]!r} {p[2]!r}\n")
    gamma_n = 2.0 * DAMP / MASS  # LAMMPS damps with m_eff gamma_n v_n, m_eff = m/2
    hooke = f"{KN!r} 0.0 {gamma_n!r} 0.0 0.0 0"
    script = os.path.join(dirname, f"in.lattice_{side}")
    with open(script, "w") as f:
        f.write(f"""units si
atom_style sphere
boundary f f f
newton on
comm_modify vel yes
read_data {os.path.basename(data)}
pair_style gran/hooke {hooke}
pair_coeff * *
neighbor {SKIN!r} bin
neigh_modify delay 0 every 1 check yes
fix integrate all nve/sphere
fix gravity all gravity 9.81 vector 0 -1 0
fix floor all wall/gran hooke {hooke} yplane 0.0 NULL
fix xwalls all wall/gran hooke {hooke} xplane 0.0 {w!r}
fix zwalls all wall/gran hooke {hooke} zplane 0.0 {w!r}
compute contacts all contact/atom
compute contact_sum all reduce sum c_contacts
thermo_style custom step ke c_contact_sum
thermo_modify norm no
timestep {DT!r}
run ${{steps}}
""")
    return script


def timed(cmd, cwd, env):
    """Wall seconds and CPU seconds (user + system, all threads and ranks) of a command."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    t = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stdout[-3000:]}")
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return (t, cpu), p.stdout


def run_drape(drape, scene, steps, threads, wait_policy, out):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), OMP_WAIT_POLICY=wait_policy)
    t, _ = timed([drape, "run", scene, "--backend", "cpu", "--steps", str(steps), "--format", "csv", "--quiet",
                  "--overwrite", "--out", out], os.path.dirname(scene), env)
    with open(os.path.join(out, "stats.json")) as f:
        last = json.load(f)["frames"][-1]
    return t, last


def run_lammps(lmp, mpirun, script, steps, ranks):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [lmp, "-in", os.path.basename(script), "-var", "steps", str(steps), "-log", "log.lammps"]
    if ranks > 1:
        cmd = [mpirun, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks)] + cmd
    t, out = timed(cmd, os.path.dirname(script), env)
    with open(os.path.join(os.path.dirname(script), "log.lammps")) as f:
        log = f.read()
    rows = re.findall(r"^\s*(\d+)\s+(\S+)\s+(\S+)\s*$", log, re.M)
    step, ke, csum = rows[-1]
    builds = int(re.search(r"Neighbor list builds = (\d+)", log).group(1))
    neighs = float(re.search(r"Ave neighs/atom = (\S+)", log).group(1))
    return t, {"step": int(step), "kinetic_energy": float(ke), "contacts": float(csum) / 2.0,
               "builds": builds, "half_neighbours_per_sphere": neighs}


def listed_pairs(csv_path, cutoff):
    """Pairs of final positions closer than cutoff (what drape's list holds at a build)."""
    pts = []
    with open(csv_path) as f:
        header = f.readline().strip().split(",")
        ix, iy, iz = header.index("x"), header.index("y"), header.index("z")
        for line in f:
            c = line.split(",")
            pts.append((float(c[ix]), float(c[iy]), float(c[iz])))
    cells = {}
    for n, p in enumerate(pts):
        cells.setdefault(tuple(int(v // cutoff) for v in p), []).append(n)
    c2, pairs = cutoff * cutoff, 0
    for (a, b, c), members in cells.items():
        for da in (-1, 0, 1):
            for db in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    for j in cells.get((a + da, b + db, c + dc), ()):
                        pj = pts[j]
                        for i in members:
                            if i < j:
                                pi = pts[i]
                                if (pi[0] - pj[0]) ** 2 + (pi[1] - pj[1]) ** 2 + (pi[2] - pj[2]) ** 2 < c2:
                                    pairs += 1
    return pairs / len(pts)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--drape", required=True, help="the drape binary")
    ap.add_argument("--drape-before", help="another drape binary (an older build) to run in the same rounds")
    ap.add_argument("--lmp", default=shutil.which("lmp"), help="the LAMMPS binary (default: lmp on the PATH)")
    ap.add_argument("--mpirun", default=shutil.which("mpirun"))
    ap.add_argument("--sides", type=int, nargs="+", default=[22, 47])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="drape threads = LAMMPS ranks")
    ap.add_argument("--precision", default="float64")
    ap.add_argument("--wait-policy", default="passive", help="OMP_WAIT_POLICY for drape")
    ap.add_argument("--short", type=int, default=200)
    ap.add_argument("--long", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--work", default="/tmp/drape_lammps_lattice", help="scratch folder for inputs and runs")
    ap.add_argument("--out", help="folder for results.json and results.md")
    a = ap.parse_args()
    drape = os.path.abspath(a.drape)
    os.makedirs(a.work, exist_ok=True)
    have_lammps = bool(a.lmp)
    if not have_lammps:
        print("LAMMPS not found (Debian package lammps): drape only", file=sys.stderr)
    configs = []  # (program, side, threads)
    inputs = {}
    for side in a.sides:
        pts = lattice(side)
        d = os.path.join(a.work, f"side{side}")
        os.makedirs(d, exist_ok=True)
        for steps in (a.short, a.long):
            write_drape_scene(os.path.join(d, f"drape_{steps}.json"), side, pts, steps, a.precision)
        inputs[side] = {"dir": d, "lammps": write_lammps_inputs(d, side, pts) if have_lammps else None}
        for t in a.threads:
            configs.append(("drape", side, t))
            if a.drape_before:
                configs.append(("drape-before", side, t))
            if have_lammps:
                configs.append(("lammps", side, t))
    times = {c: [] for c in configs}
    cpu_times = {c: [] for c in configs}
    last = {}
    for rnd in range(a.rounds):
        for c in configs:
            prog, side, t = c
            d = inputs[side]["dir"]
            pair = []  # (wall, cpu) of the short and the long run
            for steps in (a.short, a.long):
                if prog.startswith("drape"):
                    out = os.path.join(d, f"out_{prog}_{steps}_{t}")
                    binary = drape if prog == "drape" else os.path.abspath(a.drape_before)
                    wall, info = run_drape(binary, os.path.join(d, f"drape_{steps}.json"), steps, t, a.wait_policy, out)
                else:
                    wall, info = run_lammps(a.lmp, a.mpirun, inputs[side]["lammps"], steps, t)
                pair.append(wall)
            per_step = (pair[1][0] - pair[0][0]) / (a.long - a.short) * 1e6
            cpu_per_step = (pair[1][1] - pair[0][1]) / (a.long - a.short) * 1e6
            times[c].append(per_step)
            cpu_times[c].append(cpu_per_step)
            last[c] = info
            print(f"round {rnd + 1}: {prog} side {side} x{t}: {per_step:.0f} us/step wall, {cpu_per_step:.0f} cpu "
                  f"(load {os.getloadavg()[0]:.1f})", file=sys.stderr)
    rows = []
    for c in configs:
        prog, side, t = c
        info = last[c]
        row = {"program": prog, "spheres": side ** 3, "threads_or_ranks": t,
               "us_per_step_min": min(times[c]), "us_per_step_median": statistics.median(times[c]),
               "us_per_step_all": times[c], "cpu_us_per_step_min": min(cpu_times[c]),
               "cpu_us_per_step_all": cpu_times[c]}
        if prog.startswith("drape"):
            row["kinetic_energy"] = info["kinetic_energy"]
            row["contacts"] = info.get("contacts")
            builds = info.get("broad_phase_builds")
            row["rebuilds_per_1000_steps"] = None if builds is None else 1000.0 * builds / a.long
            out = os.path.join(inputs[side]["dir"], f"out_{prog}_{a.long}_{t}")
            csvs = sorted(f for f in os.listdir(out) if f.endswith(".csv"))
            cutoff = 2.0 * R * 1.001 + SKIN  # drape's cell size: the list's cutoff
            row["half_neighbours_per_sphere"] = listed_pairs(os.path.join(out, csvs[-1]), cutoff)
        else:
            row["kinetic_energy"] = info["kinetic_energy"]
            row["contacts"] = info["contacts"]
            row["rebuilds_per_1000_steps"] = 1000.0 * info["builds"] / a.long
            row["half_neighbours_per_sphere"] = info["half_neighbours_per_sphere"]
        rows.append(row)
    load = os.getloadavg()
    meta = {"machine": platform.node(), "cpu": cpu_name(), "load_average_at_end": load, "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "precision": a.precision, "omp_wait_policy": a.wait_policy, "short": a.short, "long": a.long,
            "rounds": a.rounds}
    table = ["| spheres | program | threads / ranks | wall µs/step min | median | vs LAMMPS (min) | CPU µs/step min "
             "| KE (J) | contacts | rebuilds/1000 | half neighbours/sphere |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    by = {(r["program"], r["spheres"], r["threads_or_ranks"]): r for r in rows}
    for r in rows:
        ref = by.get(("lammps", r["spheres"], r["threads_or_ranks"]))
        ratio = f"{ref['us_per_step_min'] / r['us_per_step_min']:.2f}x" if ref and r["program"] != "lammps" else ""
        table.append(f"| {r['spheres']} | {r['program']} | {r['threads_or_ranks']} | {r['us_per_step_min']:.0f} | "
                     f"{r['us_per_step_median']:.0f} | {ratio} | {r['cpu_us_per_step_min']:.0f} | {r['kinetic_energy']:.4f} | "
                     f"{r['contacts']:.0f} | "
                     f"{r['rebuilds_per_1000_steps']} | {r['half_neighbours_per_sphere']:.2f} |")
    text = "\n".join(table)
    print(json.dumps(meta))
    print(text)
    if a.out:
        os.makedirs(a.out, exist_ok=True)
        with open(os.path.join(a.out, "results.json"), "w") as f:
            json.dump({"meta": meta, "rows": rows}, f, indent=1)
        with open(os.path.join(a.out, "results.md"), "w") as f:
            f.write(json.dumps(meta) + "\n\n" + text + "\n")


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


if __name__ == "__main__":
    main()
