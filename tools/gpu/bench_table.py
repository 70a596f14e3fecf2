#!/usr/bin/env python3
"""Markdown tables from Google Benchmark JSON files of drape_bench (GPU runs):
   bench_table.py [--base BASE.json] NEW.json [CLOTH.json]
grid stages x sizes per broad phase (with base/new ratios when a baseline run of the
same call is given), cloth operators x sizes, and the copy bandwidth."""
import json
import re
import sys


def load(path):
    out = {}
    for b in json.load(open(path))["benchmarks"]:
        if b.get("error_occurred"):
            continue
        name = re.sub(r"/(real_time|min_time:[0-9.]+)", "", b["name"])
        unit = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[b["time_unit"]]
        out[name] = (b["real_time"] * unit, b)
    return out


def fmt(us):
    return f"{us / 1000:.3g} ms" if us >= 1000 else f"{us:.3g} µs"


def main(argv):
    base = None
    if argv[:1] == ["--base"]:
        base, argv = load(argv[1]), argv[2:]
    new = load(argv[0])
    for path in argv[1:]:
        new.update(load(path))
    stages = ["hash", "sort", "cells", "reorder", "collide", "step", "step_skin"]
    for prefix in ["grid", "grid_bounded"]:
        sizes = sorted({int(k.split("/")[-1]) for k in new if k.startswith(prefix + "/")})
        if not sizes:
            continue
        for prec in ["cuda_float32", "cuda_float64"]:
            if not any(k.startswith(f"{prefix}/hash/{prec}/") for k in new):
                continue
            print(f"\n{prefix} ({prec}), time per call:\n")
            print("| stage | " + " | ".join(f"{s:.0e}".replace("e+0", "e") for s in sizes) + " |")
            print("|---" * (len(sizes) + 1) + "|")
            for st in stages:
                cells = []
                for s in sizes:
                    key = f"{prefix}/{st}/{prec}/{s}"
                    if key not in new:
                        cells.append("–")
                        continue
                    c = fmt(new[key][0])
                    if base and key in base:
                        c += f" (was {fmt(base[key][0])}, ×{base[key][0] / new[key][0]:.2g})"
                    cells.append(c)
                print(f"| {st} | " + " | ".join(cells) + " |")
    # Where a whole step's time goes (us_<stage> counters of the step rows): device time
    # per stage between timestamps on cuda. That includes the device idling while the host
    # launches inside a stage, so wall minus their sum is only the host time between stages.
    steps = [k for k in sorted(new) if re.match(r"grid(_bounded)?/step(_skin)?/cuda_", k)]
    if any(any(c.startswith("us_") for c in new[k][1]) for k in steps):
        print("\nwhole step by stage (µs a step; device time between timestamps):\n")
        print("| case | wall | stages | wall − stages |")
        print("|---|---|---|---|")
        for k in steps:
            t, b = new[k]
            parts = {c[3:]: v for c, v in b.items() if c.startswith("us_")}
            device = sum(parts.values())
            listed = ", ".join(f"{name} {v:.3g}" for name, v in parts.items())
            print(f"| {k} | {fmt(t)} | {listed} | {t - device:.3g} µs |")
    cloth = sorted({k for k in new if k.startswith("cloth/")})
    if cloth:
        ops = ["gather", "substep", "substep_composed", "cg_iteration", "cg_iteration_composed", "cg_loop",
               "explicit_step", "implicit_step"]
        sizes = sorted({int(k.split("/")[-1]) for k in cloth})
        for prec in ["float32", "float64"]:
            if not any(f"/cuda/{prec}/" in k for k in cloth):
                continue
            print(f"\ncloth (cuda {prec}), time per call:\n")
            print("| op | " + " | ".join(str(s) for s in sizes) + " |")
            print("|---" * (len(sizes) + 1) + "|")
            for op in ops:
                row = []
                for s in sizes:
                    key = f"cloth/{op}/cuda/{prec}/{s}"
                    extra = ""
                    if key in new and "cg_iterations_per_step" in new[key][1]:
                        extra = f" ({new[key][1]['cg_iterations_per_step']:.0f} CG it.)"
                    if key in new and base and key in base:
                        extra += f" (was {fmt(base[key][0])}, ×{base[key][0] / new[key][0]:.2g})"
                    if key in new and "seconds_per_cg_iteration" in new[key][1]:  # a row is 8 iterations
                        row.append(fmt(1e6 * new[key][1]["seconds_per_cg_iteration"]) + " an iteration" + extra)
                        continue
                    row.append(fmt(new[key][0]) + extra if key in new else "–")
                print(f"| {op} | " + " | ".join(row) + " |")
    for k, (t, b) in sorted(new.items()):
        if k.startswith("copy/"):
            print(f"\n{k}: {b['bytes_per_second'] / 1e9:.0f} GB/s (bytes read + written), {fmt(t)} a copy")
    if base:
        for k, (t, b) in sorted(base.items()):
            if k.startswith("copy/"):
                print(f"baseline run {k}: {b['bytes_per_second'] / 1e9:.0f} GB/s")


if __name__ == "__main__":
    main(sys.argv[1:])
