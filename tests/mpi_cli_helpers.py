"""What the `mpirun -np N drape run` checks (check_mpi_cli.py, check_mpi_checkpoint.py)
share: running drape with or without mpirun, and collecting failures."""
import subprocess
import sys
import time


class Checks:
    def __init__(self, drape, mpirun):
        self.drape, self.mpirun, self.failures = drape, mpirun, []

    def check(self, cond, what):
        if not cond:
            self.failures.append(what)
            print("FAIL:", what)

    def run(self, args, ranks=1):
        """`drape run ARGS`, under `mpirun -np RANKS --oversubscribe` when RANKS > 1."""
        cmd = ([self.mpirun, "-np", str(ranks), "--oversubscribe"] if ranks > 1 else []) + [self.drape, "run"] + args
        t0 = time.time()
        try:
            return subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        finally:
            print(f"{time.time() - t0:.2f} s", ranks, "rank(s):", " ".join(args))

    def finish(self, name):
        print(name + ":", "ok" if not self.failures else f"{len(self.failures)} failure(s)")
        sys.exit(1 if self.failures else 0)
