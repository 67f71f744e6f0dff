"""Cost of one step against its floor, for every kind of step (UTS, MTS fine, MTS coarse).

For the embedded default case (or a case given as the first argument), measured in this run
in rounds (``--rounds``, 5 by default), each round a step and then its floor, so that each
ratio is of two figures taken seconds apart; the round of the median ratio is printed, with
the spread of the ratio over the rounds (on this shared machine the speed drifts by tens of
per cent within a minute: a step and a floor measured a minute apart gave ratios from 1.22
to 1.93 for the same code):

- UTS: the time per step of a whole run's stepping (``wall_time``: the run loop, recording
  included; the set-up and the initial state are not steps) against one solve with the same
  factorization (``dpbtrs`` on the reordered banded Cholesky factor, or the sparse factor);
- MTS (``--mts``, with the case's solver keys, or ``bridge`` / ``staggered`` / ratio 5 when the
  case is UTS): the whole window of a run (with the staggered coupling one compiled call,
  ``kernels.mts_windows``), the coarse step (the bridge) in a compiled call of many, and the
  fine step as a run pays it, the window less its coarse step over ``ratio`` (its share of
  the window's call and interface loads included), each against the floor of its own
  factors; also the fine step through ``Stepper.run_steps`` ``ratio`` at a time (the
  iterated coupling's way).

A solve is the compiled substitutions timed in a compiled loop. The floor of a step with
contacts is two solves plus the contact solve (the module docstring
of ``ttbs.integrate.contact``): the capacitance ``W^T S0^-1 H`` from the cached blocks of
``S0^-1`` and the ``n_c x n_c`` dense solve, both timed here in a compiled loop; without
contacts one solve. The target is 1.5 times the floor. Each step's residual (one pass over
the upper triangle of ``K, M, C``, ``kernels._residual_into``) is timed the same way and
printed beside it, with the step against the floor and the residual together: a step must
form its residual, and where the factor fills little that pass alone reads more than the
solve (``docs/performance.md``, "Why 1.5 cannot be met"). The steps are timed as the runs take
them: UTS from whole runs (after one run that loads the compiled kernels), MTS's fine steps
``ratio`` at a time through ``Stepper.run_steps`` with an interface load.

Usage: python benchmarks/step_cost.py [CASE] [--steps N] [--mts] [--rounds R]

``--steps`` shortens the runs (default: the case's whole run). A short run weighs its one-time
costs (the Green cache's first columns, the first blocks of geometry) on few steps: the
default case over 3,000 steps gives 56 us a step, over its whole run 51 us.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit

import ttbs
from ttbs.fem import ldl
from ttbs.integrate import kernels
from ttbs.integrate.base import BLOCK
from ttbs.integrate.mts import MTSIntegrator
from ttbs.integrate.stepper import State
from ttbs.integrate.uts import UTSIntegrator
from ttbs.model.system import build_system
from ttbs.results import record_plan


def best_of(f, reps: int = 3) -> float:
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        k = f()
        out.append((time.perf_counter() - t0) / k)
    return min(out)


@njit(cache=False)
def _solve_loop(kind, perm, Lp, Li, Lx, dinv, cbT, b, count):
    x = np.empty_like(b)
    work = np.empty_like(b)
    for _ in range(count):
        ldl.factor_solve_into(kind, perm, Lp, Li, Lx, dinv, cbT, b, work, x)
    return x


def solve_time(factor, n: int, count: int) -> float:
    """One solve with ``factor``: its compiled substitutions (``ttbs.fem.ldl``) timed in a
    compiled loop, as the steps call them (into room allocated once; no Python call in the
    figure: a 96-DOF solve costs 2.5 us through ``factor.solve`` and 0.6 us compiled);
    ``factor.solve`` for a factor without compiled solves."""
    b = np.random.default_rng(0).normal(size=n)
    if factor.compiled is not None:
        _solve_loop(*factor.compiled, b, 1)

        def run() -> int:
            _solve_loop(*factor.compiled, b, count)
            return count
        return best_of(run)

    def run_py() -> int:
        for _ in range(count):
            factor.solve(b)
        return count
    return best_of(run_py)


def step_loop(stepper, count: int, per_call: int) -> float:
    """Steps of one stepper alone from a random state, ``per_call`` at a time through
    ``Stepper.run_steps`` with an extra (interface) load, the geometry prepared in blocks of
    ``BLOCK`` steps as the runs prepare it."""
    n = stepper.n
    rng = np.random.default_rng(1)
    s0 = State(1e-6 * rng.normal(size=n), 1e-6 * rng.normal(size=n), 1e-6 * rng.normal(size=n))
    loads = rng.normal(size=(per_call, n))
    dt = stepper.scheme.dt
    per_block = max(BLOCK // per_call, 1) * per_call

    def run() -> int:
        s = s0
        for k0 in range(0, count, per_call):
            j = k0 % per_block
            if j == 0:
                stepper.prepare(dt * np.arange(k0 + 1, k0 + 1 + per_block))
            s, _ = stepper.run_steps(s, j, per_call, loads)
        return count - count % per_call if count % per_call else count
    run()  # loads the compiled kernels
    return best_of(run)


@njit(cache=False)
def _residual_loop(F, Rp, Ri, X3, sym, S, count):
    res = np.empty(F.shape[0])
    kr = np.zeros(F.shape[0])
    for _ in range(count):
        res[:] = F
        kernels._residual_into(res, Rp, Ri, X3, sym, S, kr)
    return res


def residual_time(stepper, count: int) -> float:
    """One residual of ``stepper`` (:func:`kernels._residual_into` on its arrays, from a random
    interleaved state) in a compiled loop."""
    S = np.random.default_rng(2).normal(size=(stepper.n, 3))
    args = (stepper._F, *stepper._R, S)
    _residual_loop(*args, 1)

    def run() -> int:
        _residual_loop(*args, count)
        return count
    return best_of(run)


@njit(cache=False)
def _contact_loop(G, slots, changed, Gs, W, Hw, A_vehicle, inv_kappa, rhs, count):
    x = rhs
    for _ in range(count):
        A = kernels.capacitance(G, slots, changed, Gs, W, Hw, A_vehicle, inv_kappa)
        x = np.linalg.solve(A, rhs)
    return x


def contact_time(stepper, count: int = 2000) -> float:
    """The contact solve of a step: the capacitance from the cached blocks (no contact changed
    element) and its dense solve, in a compiled loop (0 without contacts)."""
    ct = stepper.contact
    if not ct.nc:
        return 0.0
    stepper.prepare(stepper.scheme.dt * np.arange(1, 2))
    ct.select(0)
    D = ct.D[:, : ct.w]
    slots = ct.cache.slots(D.ravel()).reshape(D.shape)
    args = (ct.cache.G, slots, np.ones(ct.nc, dtype=np.bool_), ct._Gs, ct.Hw.copy(), ct.Hw,
            ct.A_vehicle, ct.inv_kappa, np.ones(ct.nc))
    _contact_loop(*args, 1)  # fills the blocks, compiles
    args = (*args[:2], np.zeros(ct.nc, dtype=np.bool_), *args[3:])

    def run() -> int:
        _contact_loop(*args, count)
        return count
    return best_of(run)


def floor_of(stepper, solve: float) -> tuple[float, float]:
    """The floor of a step (two solves and the contact solve, or one solve) and the contact
    solve's part of it."""
    c = contact_time(stepper)
    return (2 * solve + c if stepper.contact.nc else solve), c


def _rounds(measure, rounds: int) -> list[dict[str, float]]:
    """``rounds`` calls of ``measure`` (a dict of times, one of them a step and the floor it is
    held to, measured one after the other): on a shared machine whose speed drifts by tens of
    per cent over a minute, a ratio of two figures taken a minute apart measures the drift."""
    return [measure() for _ in range(rounds)]


def _median_round(out: list[dict[str, float]], key: str) -> tuple[dict[str, float], str]:
    """The round whose ratio ``key`` is the median, and the spread of that ratio."""
    r = sorted(out, key=lambda d: d[key])
    spread = f"{r[0][key]:.2f}-{r[-1][key]:.2f} over {len(r)} rounds"
    return r[len(r) // 2], spread


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("case", nargs="?", default=None)
    ap.add_argument("--steps", type=int, default=None,
                    help="steps a run (default: the case's whole run)")
    ap.add_argument("--mts", action="store_true", help="also the MTS fine and coarse steps")
    ap.add_argument("--rounds", type=int, default=5,
                    help="rounds of step-then-floor measurements (the median is printed)")
    args = ap.parse_args()
    case = ttbs.load_case(args.case)
    if args.steps is not None:
        case = case.with_updates({"solver.t_end": args.steps * case.solver.dt})
    system = build_system(case)
    rec = record_plan(system).dofs
    uts = UTSIntegrator(system, rec)
    if args.steps is None:
        args.steps = uts.n_steps

    def run_uts() -> float:
        h = UTSIntegrator(system, rec).run()
        return h.wall_time / h.counters["n_steps"]
    run_uts()  # loads the compiled kernels (a one-time cost of a process)

    def uts_round() -> dict[str, float]:
        step = run_uts()
        solve = solve_time(uts.factor, system.n, args.steps)
        floor, ctime = floor_of(uts.stepper, solve)
        res = residual_time(uts.stepper, args.steps)
        return {"step": step, "solve": solve, "contact": ctime, "floor": floor,
                "ratio": step / floor, "res": res, "with_res": step / (floor + res)}
    u, spread = _median_round(_rounds(uts_round, args.rounds), "ratio")
    print(f"case {case.name!r}: {system.n} DOFs, {uts.contact.nc} contacts, "
          f"{len(system.force_offset)} moving forces, factor {uts.stepper.factor_info()['kind']}"
          f" (half bandwidth {uts.factor.bandwidth}); the round of the median ratio")
    print(f"UTS  one step : {u['step'] * 1e6:9.1f} us   one solve {u['solve'] * 1e6:8.1f} us   "
          f"contact solve {u['contact'] * 1e6:6.1f} us   floor {u['floor'] * 1e6:7.1f} us   "
          f"step/floor {u['ratio']:5.2f}   ({spread})")
    print(f"     residual : {u['res'] * 1e6:9.1f} us   step/(floor + residual) "
          f"{u['with_res']:5.2f}")
    if not args.mts:
        return
    if case.solver.method != "mts":
        case = case.with_updates({"solver.method": "mts", "solver.partition": "bridge",
                                  "solver.coupling": "staggered", "solver.ratio": 5})
    msys = build_system(case)
    mts = MTSIntegrator(msys, record_plan(msys).dofs)
    m = mts.m

    def run_mts() -> float:
        h = MTSIntegrator(msys, record_plan(msys).dofs).run()
        return h.wall_time / (h.counters["n_steps"] / m)  # a window
    run_mts()
    n_c = max(args.steps // m, 64)

    def mts_round() -> dict[str, float]:
        window = run_mts()
        coarse = step_loop(mts.coarse, n_c, 64)  # in a compiled call, as a window takes it
        fs = solve_time(mts.fine.factor, mts.fine.n, args.steps)
        cs = solve_time(mts.coarse.factor, mts.coarse.n, n_c)
        ffl, fct = floor_of(mts.fine, fs)
        cfl, _ = floor_of(mts.coarse, cs)
        fine = step_loop(mts.fine, args.steps, m)
        in_run = (window - coarse) / m  # a fine step's share of a whole window
        fr = residual_time(mts.fine, args.steps)
        cr = residual_time(mts.coarse, n_c)
        return {"window": window, "coarse": coarse, "fs": fs, "cs": cs, "ffl": ffl,
                "fct": fct, "cfl": cfl, "fine": fine, "in_run": in_run,
                "fine_ratio": in_run / ffl, "coarse_ratio": coarse / cfl, "fr": fr, "cr": cr,
                "fine_res": in_run / (ffl + fr), "coarse_res": coarse / (cfl + cr)}
    out = _rounds(mts_round, args.rounds)
    f, f_spread = _median_round(out, "fine_ratio")
    c, c_spread = _median_round(out, "coarse_ratio")
    print(f"MTS {case.solver.partition}/{case.solver.coupling}, ratio {m}: F {mts.fine.n} DOFs "
          f"({mts.fine.factor_info()['kind']}), C {mts.coarse.n} DOFs "
          f"({mts.coarse.factor_info()['kind']}); window in one call: "
          f"{getattr(mts, 'compiled', False)}")
    print(f"  fine step  : {f['in_run'] * 1e6:9.1f} us   one solve {f['fs'] * 1e6:8.1f} us   "
          f"contact solve {f['fct'] * 1e6:6.1f} us   floor {f['ffl'] * 1e6:7.1f} us   "
          f"step/floor {f['fine_ratio']:5.2f}   ({f_spread}; the window less its coarse step, "
          f"over {m})")
    print(f"  coarse step: {c['coarse'] * 1e6:9.1f} us   one solve {c['cs'] * 1e6:8.1f} us   "
          f"{'':28s}floor {c['cfl'] * 1e6:7.1f} us   step/floor {c['coarse_ratio']:5.2f}   "
          f"({c_spread})")
    print(f"  residuals  : fine {f['fr'] * 1e6:.1f} us, coarse {c['cr'] * 1e6:.1f} us   "
          f"step/(floor + residual): fine {f['fine_res']:5.2f}, coarse {c['coarse_res']:5.2f}")
    print(f"  window     : {f['window'] * 1e6:9.1f} us   ({m} fine steps {m} at a call through "
          f"Stepper.run_steps: {f['fine'] * 1e6:.1f} us each)")


if __name__ == "__main__":
    main()
