"""How long planecam takes to refuse large degenerate inputs (the checks are O(N) or
O(N log N); the issue-9 report had 9 to 18 s for 100 000 collinear points with the old
quadratic repeated-point search).

    python benchmarks/degenerate_input.py [N]

prints the median of 5 runs per case.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

import numpy as np
import planecam as pc


def median_time(fn: Callable[[], object], runs: int = 5) -> tuple[float, str]:
    times, outcome = [], ""
    for _ in range(runs):
        start = time.perf_counter()
        try:
            r = fn()
            outcome = "solved" if not hasattr(r, "status") else f"status {list(r.status)}"
        except pc.PlanecamError as e:
            outcome = f"{type(e).__name__}({getattr(e, 'reason', '') or e.argument})"
        times.append(time.perf_counter() - start)
    return float(np.median(times)), outcome


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    pp = (320.0, 240.0)
    line = np.c_[np.linspace(0, 1, n), np.linspace(0, 2, n)]
    pixels = np.c_[np.linspace(0, 100, n), np.linspace(3, 7, n) ** 2]
    rng = np.random.default_rng(0)
    general = rng.uniform(-1, 1, (n, 2))
    on_a_line = np.c_[np.linspace(0, 100, n), np.linspace(3, 7, n)]
    cases = {
        "solve_p4p, collinear object points": lambda: pc.solve_p4p(line, pixels, pp),
        "estimate, collinear object points": lambda: pc.estimate(line, pixels, pp),
        "solve_p4p, 3-D collinear points": lambda: pc.solve_p4p(
            np.c_[line, line[:, 0]], pixels, pp
        ),
        "solve_p4p, all points repeated": lambda: pc.solve_p4p(np.zeros((n, 2)), pixels, pp),
        "solve_p4p, collinear pixels": lambda: pc.solve_p4p(general, on_a_line, pp),
        "solve_p4p_batch, one collinear row": lambda: pc.solve_p4p_batch(line, pixels[None], pp),
    }
    print(f"N = {n} points, median of 5 runs")
    for name, fn in cases.items():
        seconds, outcome = median_time(fn)
        print(f"  {name:40s} {seconds:8.3f} s  {outcome}")


if __name__ == "__main__":
    main()
