#!/usr/bin/python3
"""A plain scipy simulator against ejectid's, on the same run, in one go.

The run: the 0-0 ejection of the k36dm seat to 1.5 s. The scipy side is the
independent oracle (tests/oracle/seatsim.py: numpy, scipy's RK45 with event
location), with the 750 samples of the benchmark, timed in process CPU time
over --repeats runs, once at its own tolerances and once loosened (rtol
1e-6, max step 5 ms; the script prints how far that moves it, against
ejectid's budget of 1 mm and 0.01 deg). The ejectid side is
simulator_benchmark's BM_Simulate00 (CPU time per run). Prints both and the
ratios.

  cmake --build build -j1 --target simulator_benchmark
  /usr/bin/python3 scripts/scipy_speed.py [--oracle DIR] [--benchmark PATH]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--oracle", default=os.path.join(ROOT, "tests", "oracle"),
                    help="folder holding the oracle's seatsim.py (default: tests/oracle)")
    ap.add_argument("--benchmark", default=os.path.join(ROOT, "build", "model", "simulator_benchmark"),
                    help="ejectid's simulator_benchmark executable")
    ap.add_argument("--seat", default=os.path.join(ROOT, "model", "seats", "k36dm.yaml"))
    ap.add_argument("--repeats", type=int, default=5, help="scipy runs per setting (>= 1)")
    a = ap.parse_args()
    if a.repeats < 1:
        ap.error("--repeats: must be >= 1")
    if not os.path.isfile(os.path.join(a.oracle, "seatsim.py")):
        sys.exit(f"scipy_speed: {a.oracle}/seatsim.py not found: pass --oracle DIR "
                 "(the oracle's folder, tests/oracle once merged)")
    if not os.access(a.benchmark, os.X_OK):
        sys.exit(f"scipy_speed: {a.benchmark}: not an executable; build the simulator_benchmark target")
    if not os.path.isfile(a.seat):
        sys.exit(f"scipy_speed: {a.seat}: no such seat file")
    return a


TIMES = [1e-3 + 2e-3 * i for i in range(750)]  # BM_Simulate00's samples, 0.001 .. 1.499 s


def time_scipy(a, **run_kw):
    """CPU seconds per 0-0 run to 1.5 s with BM_Simulate00's 750 samples, and
    the samples (x, y, z of C, pitch, roll) of the last run."""
    sys.path.insert(0, a.oracle)
    import seatsim  # noqa: E402 (the oracle's folder is only known here)
    doc, p = seatsim.load_seat(a.seat)
    cfg = seatsim.Config(seatsim.Seat(doc, p))
    seatsim.Sim(cfg).run(1.5, **run_kw).sample(TIMES)  # warm-up: first-call costs
    t0 = time.process_time()
    for _ in range(a.repeats):
        out = seatsim.Sim(cfg).run(1.5, **run_kw).sample(TIMES)
    return (time.process_time() - t0) / a.repeats, out


def time_ejectid(a):
    """CPU seconds per BM_Simulate00 iteration (its JSON file output: the
    console shows the benchmark's own summary)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "simulate.json")
        subprocess.run([a.benchmark, "--benchmark_filter=^BM_Simulate00$", f"--benchmark_out={out}",
                        "--benchmark_out_format=json"], check=True, capture_output=True)
        with open(out) as f:
            runs = json.load(f)["benchmarks"]
    for b in runs:
        if b["name"] == "BM_Simulate00":
            scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
            return b["cpu_time"] * scale
    sys.exit("scipy_speed: BM_Simulate00 missing from the benchmark's output")


def main():
    a = parse_args()
    ejectid_s = time_ejectid(a)
    own_s, own = time_scipy(a)
    budget_s, loose = time_scipy(a, max_step=5e-3, rtol=1e-6, atol=1e-8)
    dx = max(abs(u[0] - v[0]) for u, v in zip(own, loose))
    dz = max(abs(u[2] - v[2]) for u, v in zip(own, loose))
    dth = max(abs(u[3] - v[3]) for u, v in zip(own, loose)) * 57.29577951308232
    print(f"0-0 run to 1.5 s with 750 samples, CPU time per run (load average {os.getloadavg()[0]:.1f}):")
    print(f"  ejectid (simulator_benchmark BM_Simulate00):          {ejectid_s * 1e3:9.3f} ms")
    print(f"  scipy oracle, its tolerances (RK45 rtol 1e-8, 1 ms):  {own_s * 1e3:9.1f} ms"
          f"  = {own_s / ejectid_s:6.0f}x ejectid")
    print(f"  scipy oracle loosened (RK45 rtol 1e-6, 5 ms):         {budget_s * 1e3:9.1f} ms"
          f"  = {budget_s / ejectid_s:6.0f}x ejectid (aim: >= 500x)")
    print(f"  loosened against its own tolerances: max |dx| {dx:.1e} m, |dz| {dz:.1e} m, "
          f"|dtheta| {dth:.1e} deg (budget 1e-3 m, 0.01 deg)")


if __name__ == "__main__":
    main()
