#!/usr/bin/env python3
"""costate's Lyapunov / Stein / Sylvester solvers against SciPy, side by side in one run.

Usage (from the repository root, after `bash peers/setup.sh casadi`; runs in that venv):

    python3 scripts/compare_lyapunov.py [--quick] [--runs N]
    python3 scripts/compare_lyapunov.py --write-fixtures

The systems are seeded (runtime/tests/common/seeded.rs defines them, this script repeats the
definition bit for bit: SplitMix64, seed 1000 + n, A0, H, B0 column by column, s = 1/sqrt(n)):
continuous A = s A0 - I, Q = H H'/n; discrete A = 1.2 s A0; Sylvester A = s A0 + I,
B = s B0 + I, C = H; n = 4, 16, 64, 256.

--write-fixtures stores SciPy's solutions for n = 4, 16, 64 as .npy (float64) in
runtime/tests/fixtures/ for `cargo test -p costate --test lyapunov`. Otherwise the script times
SciPy (timeit, single-threaded BLAS), runs `cargo bench -p costate --bench lyapunov`, and prints
per equation and size: SciPy's median, ours, the ratio, the relative difference between
the two solutions (ours read from the bench's dump, see runtime/benches/lyapunov.rs) and our
Smith doubling steps (a measure of the work that does not depend on the machine's load), and draws
the table as docs/figures/lyapunov.png (out/figures/ with --quick).
"""

import argparse
import json
import os
import subprocess
import sys
import timeit
from pathlib import Path

import peers

peers.use_venv("casadi")

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg as sl  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FIX = ROOT / "runtime" / "tests" / "fixtures"
SIZES = [4, 16, 64, 256]
FIXTURE_SIZES = [4, 16, 64]
EQUATIONS = ["continuous", "discrete", "sylvester"]
MASK = (1 << 64) - 1


def splitmix(seed):
    """costate::adp::plant::ProbingNoise(1.0, seed): uniform on [-1, 1)."""
    state = seed ^ 0x9E3779B97F4A7C15
    while True:
        state = (state + 0x9E3779B97F4A7C15) & MASK
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        z ^= z >> 31
        yield 2.0 * ((z >> 11) / float(1 << 53)) - 1.0


def seeded(n):
    g = splitmix(1000 + n)

    def nxt():
        v = np.array([next(g) for _ in range(n * n)])
        return v.reshape((n, n), order="F")

    s = 1.0 / np.sqrt(n)
    a0 = nxt() * s
    h = nxt()
    b0 = nxt() * s
    q = h @ h.T / n
    eye = np.eye(n)
    return {
        "continuous": (a0 - eye, q),
        "discrete": (a0 * 1.2, q),
        "sylvester": (a0 + eye, b0 + eye, h),
    }


def scipy_solve(eq, args):
    """A'X + XA + Q = 0, A'XA - X + Q = 0, AX + XB = C in SciPy's conventions."""
    if eq == "continuous":
        a, q = args
        return lambda: sl.solve_continuous_lyapunov(a.T, -q)
    if eq == "discrete":
        a, q = args
        return lambda: sl.solve_discrete_lyapunov(a.T, q)
    a, b, c = args
    return lambda: sl.solve_sylvester(a, b, c)


def write_fixtures():
    for n in FIXTURE_SIZES:
        sys_ = seeded(n)
        for eq in EQUATIONS:
            x = scipy_solve(eq, sys_[eq])()
            path = FIX / f"lyapunov_{eq}_n{n}.npy"
            np.save(path, np.ascontiguousarray(x))
            print(f"wrote {path.relative_to(ROOT)} ({path.stat().st_size} bytes)")


def time_scipy(quick):
    out = {}
    for n in SIZES:
        sys_ = seeded(n)
        for eq in EQUATIONS:
            f = scipy_solve(eq, sys_[eq])
            number = max(1, int(2e-1 / max(timeit.timeit(f, number=1), 1e-7)))
            if quick:
                number = max(1, number // 4)
            reps = timeit.repeat(f, number=number, repeat=5 if quick else 15)
            out[f"{eq}{n}"] = float(np.median(reps)) / number * 1e6  # us
    return out


def run_bench(quick):
    dump = Path(os.environ.get("TMPDIR", "/tmp")) / "costate-lyapunov-solutions"
    dump.mkdir(parents=True, exist_ok=True)
    # only the groups this script reads (the method and split groups take minutes at n = 256)
    cmd = ["cargo", "bench", "-p", "costate", "--bench", "lyapunov", "--", "^lyapunov_(continuous|discrete|sylvester)/"]
    if quick:
        cmd += ["--warm-up-time", "0.2", "--measurement-time", "0.5"]
    print("$", " ".join(cmd), flush=True)
    env = dict(os.environ, COSTATE_LYAPUNOV_DUMP=str(dump))
    subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, env=env)
    crit = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "criterion"
    res = {}
    for eq in EQUATIONS:
        for n in SIZES:
            est = json.load(open(crit / f"lyapunov_{eq}" / str(n) / "new" / "estimates.json"))
            res[f"{eq}{n}"] = est["median"]["point_estimate"] / 1e3  # us
    return res, dump


def accuracy(dump):
    """The relative difference to SciPy's solution and our Smith steps (0: Bartels-Stewart)."""
    out, steps = {}, {}
    for n in SIZES:
        sys_ = seeded(n)
        for eq in EQUATIONS:
            ref = scipy_solve(eq, sys_[eq])()
            ours = np.fromfile(dump / f"{eq}_n{n}.f64", dtype="<f8").reshape((n, n), order="F")
            out[f"{eq}{n}"] = np.linalg.norm(ours - ref) / np.linalg.norm(ref)
            st = dump / f"{eq}_n{n}.steps"
            steps[f"{eq}{n}"] = st.read_text().strip() if st.exists() else "?"
    return out, steps


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write-fixtures", action="store_true")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--runs", type=int, default=1, help="interleaved runs; the table shows medians")
    args = ap.parse_args()
    if args.write_fixtures:
        write_fixtures()
        return
    print(f"SciPy {scipy.__version__}, numpy {np.__version__}; single-threaded BLAS")
    scipy_runs, ours = [], []
    for _ in range(args.runs):
        scipy_runs.append(time_scipy(args.quick))
        o, dump = run_bench(args.quick)
        ours.append(o)
    acc, steps = accuracy(dump)
    med = lambda rs, k: float(np.median([r[k] for r in rs]))  # noqa: E731
    print(f"{'equation':<11}{'n':>5}{'SciPy us':>12}{'costate us':>12}{'ratio':>8}{'rel. diff':>11}{'steps':>7}  goal <= 0.1x")
    ok = True
    for eq in EQUATIONS:
        for n in SIZES:
            k = f"{eq}{n}"
            sp, us = med(scipy_runs, k), med(ours, k)
            r = us / sp
            ok &= r <= 0.1 and acc[k] <= 1e-10
            print(f"{eq:<11}{n:>5}{sp:>12.1f}{us:>12.1f}{r:>8.3f}{acc[k]:>11.1e}{steps[k]:>7}  {'met' if r <= 0.1 else 'missed'}")
    print("all goals met" if ok else "some goals missed")
    series = []
    for eq, color in zip(EQUATIONS, ("C0", "C1", "C2")):
        series.append((f"{eq}: costate", [med(ours, f"{eq}{n}") for n in SIZES], color + "o-"))
        series.append((f"{eq}: SciPy", [med(scipy_runs, f"{eq}{n}") for n in SIZES], color + "s--"))
    peers.plot_sizes("lyapunov", f"Lyapunov / Stein / Sylvester solves, costate vs SciPy {scipy.__version__} "
                     f"(medians, one thread)", SIZES, series, args.quick)


if __name__ == "__main__":
    main()
