"""The cost of a UTS step on each factor a time stepper can take, side by side in one run.

A stepper's factor (``SPDFactor(..., compiled=True)``) is the band or the sparse ``L D L^T``
of SuperLU or, where scikit-sparse is installed, of CHOLMOD, all solved by the compiled
substitutions, so that a step is one compiled call. This script builds the case's UTS stepper
on each of them (the band forced by skipping the sparse trial: what a stepper took before
round 17 with cholespy installed, whose factor does not report its size) and times
``Stepper.run_steps`` over the same steps from rest, best of three, printing each against
SuperLU's. ``docs/performance.md`` ("The step with the optional solver backends installed")
holds the figures.

Usage::

    python benchmarks/step_backends.py [case] [--steps N]
"""

from __future__ import annotations

import argparse
import importlib.resources as ir
import time

import numpy as np

import ttbs
import ttbs.fem.factor as factor
from ttbs.integrate.stepper import State
from ttbs.integrate.uts import UTSIntegrator
from ttbs.model.system import build_system
from ttbs.results import record_plan


def step_cost(system, choice: str, steps: int) -> tuple[str, float, bool]:  # noqa: ANN001
    """The factor kind, the microseconds a step (best of three) and whether it is compiled."""
    real_n, real_backends = factor.SPARSE_TRIAL_N, factor.available_backends
    try:
        if choice == "band":
            factor.SPARSE_TRIAL_N = 10**12
        else:
            factor.available_backends = lambda: [choice]
        st = UTSIntegrator(system, record_plan(system).dofs).stepper
    finally:
        factor.SPARSE_TRIAL_N, factor.available_backends = real_n, real_backends
    zero = State(np.zeros(st.n), np.zeros(st.n), np.zeros(st.n))
    st.prepare(st.scheme.dt * np.arange(1, steps + 1))
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        st.run_steps(zero, 0, steps)
        best = min(best, time.perf_counter() - t0)
    return st.factor.kind, best / steps * 1e6, st._fusable


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("case", nargs="?", default="default")
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args()
    case = ttbs.load_case(str(ir.files("ttbs") / "cases" / f"{args.case}.toml"))
    system = build_system(case)
    choices = ["superlu", "band"] + (["cholmod"] if "cholmod" in factor.available_backends()
                                     else [])
    rows = [(c, *step_cost(system, c, args.steps)) for c in choices]
    ref = rows[0][2]
    print(f"case {args.case!r}, {args.steps} steps from rest, best of three")
    print(f"{'factor asked':<14}{'taken':<10}{'compiled':>9}{'us a step':>11}{'/ SuperLU':>11}")
    for c, kind, us, fused in rows:
        print(f"{c:<14}{kind:<10}{str(fused):>9}{us:>11.1f}{us / ref:>11.2f}")


if __name__ == "__main__":
    main()
