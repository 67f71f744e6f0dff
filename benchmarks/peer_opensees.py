"""Peer benchmark: ttbs against OpenSees (openseespy) on the moving-force simply supported beam.

The beam of ``benchmarks/scale.py`` (L = 20 m, EI = 3.777e11 N m2, 33.9 t/m) under one force of
170 kN at 300 km/h entering at the left support at t = 0; 4,000 steps of 1e-4 s (the force is
on the span for 0.24 s, then the beam vibrates freely), no damping, consistent mass,
average-acceleration Newmark (beta 1/4, gamma 1/2), the same mesh of N equal elements in both
codes, from rest.

OpenSees is modelled the way its users write a moving load: ``elasticBeamColumn`` elements in
2D (3 DOFs a node, pinned left, roller right, ``-cMass``), and for every interior node one
``Path`` time series with its hat-function share of the load (0, 1, 0 at the times the force
is at the previous node, at the node and at the next: exact for the linear share at constant
speed) in its own ``Plain`` pattern; ``numberer RCM``, ``system BandSPD`` (the fastest of
BandSPD, ProfileSPD, BandGeneral, SparseSYM and UmfPack measured here), ``integrator Newmark
0.5 0.25``, ``algorithm Linear -factorOnce`` (one factorization), ``analysis Transient``, one
``analyze(4000, 1e-4)`` call with a ``Node`` recorder of the midspan deflection (a file, read
after the run: the least Python per step).

ttbs runs the same beam as a case (``bridge.model = "beam"``, ``train.vehicles = [{type =
"moving-force", ...}]``, ``solver.method = "uts"``) through :func:`ttbs.simulate`; its loads
are the consistent (Hermite) shares of the force.

Both midspan deflection histories are checked against the modal series of the moving force
(``tests/analytical/oracles.py``, 60 modes): the largest error over the 4,001 instants,
relative to the largest deflection of the series, must be below ``TOL`` (``TOL_FINE`` from
10,000 elements, where Newmark's solution itself is 1e-3 from the series).

Timed, for each size, interleaved (OpenSees, ttbs, OpenSees, ttbs, ...) ``--repeat`` times in
this one process, the median reported (the machine may be shared and noisy):

- *stepping*: OpenSees ``analyze``; ttbs the time-stepping loop (``wall_time`` of the result);
- *whole*: model build, stepping and getting the midspan history back (ttbs: the whole
  ``simulate`` call, with the eigen-analysis and the result dataset; OpenSees: from ``wipe``
  to the recorder file read).

Also the coupled case: four ICE3 coaches at 300 km/h over one 32 m span on 294 m of ballasted
track with 0.2 m rail elements (``elements_per_bay = 3`` on 0.6 m sleepers), dt 1e-4 s over
2.25 s (22,500 steps), timed as a whole ``ttbs run`` process (start to exit).

    python benchmarks/peer_opensees.py [--sizes 100,1000,10000] [--repeat 3] [--no-coupled]

openseespy is not a dependency of ttbs (``pip install -e .[bench]`` installs it).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

L, EI, MASS, P = 20.0, 3.777e11, 33900.0, 170e3
E, A = 3.45e10, 8.8889  # the box girder of docs/reference-data.md (axial DOFs of OpenSees)
SPEED = 300.0 / 3.6
DT, STEPS = 1e-4, 4000
TOL = 1e-3
"""Largest midspan error over the run / largest modal-series deflection, up to 1,000 elements."""
TOL_FINE = 3e-3
"""The same from 10,000 elements (2 mm): Newmark's own solution is 9.9e-4 from the series there
(with the residual in extended precision: the force crosses four elements a step), and each
code's factor adds its rounding on top (measured 1e-6 of a solve; 5e-4 on the run between the
band and SuperLU, ``docs/performance.md``): some 1.5e-3 in all, doubled for what differs
between codes and machines. OpenSees measures 2.8e-3 against it, ttbs 1.7e-3."""


def tolerance(n_el: int) -> float:
    return TOL if n_el < 10000 else TOL_FINE

COUPLED = """\
name = "peer-coupled"
description = "Four ICE3 coaches, one 32 m span, 294 m of track, 0.2 m rail elements"

[train]
speed_kmh = 300.0
head = 95.0                      # the last axle at 0.8 m: the whole train on the track

[[train.vehicles]]
type = "ice3-coach"
count = 4

[track]
model = "layered"                # the default ballasted track
sleeper_spacing = 0.6
elements_per_bay = 3             # 0.2 m rail elements
approach = [131.0, 131.0]        # 131 + 32 + 131 = 294 m

[bridge]
model = "beam"
spans = [32.0]
EI = 3.777e11
mass = 33900.0
elements_per_span = 16

[solver]
method = "uts"
dt = 1e-4
t_end = 2.25
"""


# ------------------------------------------------------------------------------ the two codes


def opensees_run(n_el: int, folder: str) -> dict:
    """Build and run the beam in openseespy; times and the midspan deflection history."""
    import openseespy.opensees as ops

    t_start = time.perf_counter()
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    h = L / n_el
    for i in range(n_el + 1):
        ops.node(i, i * h, 0.0)
    ops.fix(0, 1, 1, 0)
    ops.fix(n_el, 0, 1, 0)
    ops.geomTransf("Linear", 1)
    for i in range(n_el):
        ops.element("elasticBeamColumn", i, i, i + 1, A, E, EI / E, 1, "-mass", MASS, "-cMass")
    for i in range(1, n_el):  # the hat-function share of node i: 0 -> 1 -> 0 in time
        t_i = i * h / SPEED
        ops.timeSeries("Path", i, "-time", t_i - h / SPEED, t_i, t_i + h / SPEED,
                       "-values", 0.0, 1.0, 0.0)
        ops.pattern("Plain", i, i)
        ops.load(i, 0.0, -P, 0.0)
    mid = n_el // 2
    out = os.path.join(folder, f"opensees-mid-{n_el}.txt")
    ops.recorder("Node", "-file", out, "-node", mid, "-dof", 2, "disp")
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system("BandSPD")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.algorithm("Linear", "-factorOnce")
    ops.analysis("Transient")
    t0 = time.perf_counter()
    ok = ops.analyze(STEPS, DT)
    t_step = time.perf_counter() - t0
    ops.wipe()  # closes the recorder
    w = np.concatenate([[0.0], np.loadtxt(out)])
    t_whole = time.perf_counter() - t_start
    if ok != 0:
        raise RuntimeError(f"OpenSees analyze failed ({ok}) at {n_el} elements")
    return {"step_s": t_step, "whole_s": t_whole, "w": w}


def ttbs_case(n_el: int) -> dict:
    return {
        "name": f"peer-{n_el}",
        "train": {"speed": SPEED, "head": 0.0, "vehicles": [
            {"type": "moving-force", "axles": [{"offset": 0.0, "load": P}], "length": 1.0}]},
        "bridge": {"model": "beam", "spans": [L], "EI": EI, "mass": MASS,
                   "elements_per_span": n_el, "damping": {"alpha": 0.0, "beta": 0.0}},
        "solver": {"method": "uts", "dt": DT, "t_end": STEPS * DT},
        "output": {"probes": [{"name": "mid", "x": L / 2, "on": "bridge"}]},
    }


def ttbs_run(n_el: int) -> dict:
    import ttbs

    t0 = time.perf_counter()
    ds = ttbs.simulate(ttbs_case(n_el)).dataset
    w = ds["displacement"].sel(probe="mid").values
    t_whole = time.perf_counter() - t0
    if ds.attrs["n_steps"] != STEPS:
        raise RuntimeError(f"ttbs ran {ds.attrs['n_steps']} steps, not {STEPS}")
    return {"step_s": float(ds.attrs["wall_time"]), "whole_s": t_whole, "w": w}


def oracle() -> np.ndarray:
    from tests.analytical.oracles import moving_force_modal

    t = DT * np.arange(STEPS + 1)
    return np.asarray(moving_force_modal(L / 2, t, L, EI, MASS, P, SPEED, n_modes=60))


def error(w: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(w - ref)) / np.max(np.abs(ref)))


# ------------------------------------------------------------------------------ the run


def peer(sizes: list[int], repeat: int) -> None:
    import openseespy.opensees as ops  # noqa: F401 - fail early without it

    import ttbs

    ref = oracle()
    print(f"moving force {P / 1e3:.0f} kN at {SPEED * 3.6:.0f} km/h over a simply supported "
          f"{L:g} m beam, {STEPS} steps of {DT:g} s, no damping; openseespy "
          f"{_opensees_version()}, ttbs {ttbs.__version__}, numpy {np.__version__}")
    print(f"midspan: the modal series peaks at {1e3 * np.max(np.abs(ref)):.4f} mm; "
          f"tolerance {TOL:.1%} of it on the largest error over the run ({TOL_FINE:.1%} from "
          "10,000 elements)")
    ttbs_run(sizes[0])  # warm-up: the first call imports the lazily loaded modules
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for n_el in sizes:
            runs: dict[str, list[dict]] = {"os": [], "tt": []}
            for _ in range(repeat):
                runs["os"].append(opensees_run(n_el, folder))
                runs["tt"].append(ttbs_run(n_el))
            med = {k: {q: statistics.median(r[q] for r in v) for q in ("step_s", "whole_s")}
                   for k, v in runs.items()}
            err = {k: error(v[-1]["w"], ref) for k, v in runs.items()}
            rows.append((n_el, med, err, runs))
            _print_row(n_el, med, err)
    print()
    print(f"{'elements':>9}{'OS step s':>11}{'ttbs step s':>13}{'ratio':>8}"
          f"{'OS whole s':>12}{'ttbs whole s':>14}{'ratio':>8}{'err OS':>9}{'err ttbs':>10}")
    for n_el, med, err, runs in rows:
        print(f"{n_el:>9}{med['os']['step_s']:>11.3f}{med['tt']['step_s']:>13.3f}"
              f"{med['os']['step_s'] / med['tt']['step_s']:>8.1f}"
              f"{med['os']['whole_s']:>12.3f}{med['tt']['whole_s']:>14.3f}"
              f"{med['os']['whole_s'] / med['tt']['whole_s']:>8.1f}"
              f"{err['os']:>9.2e}{err['tt']:>10.2e}")
        ratios = [o["step_s"] / t["step_s"] for o, t in zip(runs["os"], runs["tt"], strict=True)]
        print(f"{'':>9}  stepping ratio of each repeat: "
              + ", ".join(f"{r:.1f}" for r in ratios))
    bad = [(n, k) for n, _, err, _ in rows for k, e in err.items() if e > tolerance(n)]
    if bad:
        print(f"FAILED: error above the tolerance of the modal series: {bad}")
    print("target: ttbs at least 5x faster in stepping at every size: "
          + ("met" if all(m["os"]["step_s"] >= 5 * m["tt"]["step_s"] for _, m, _, _ in rows)
             else "NOT met"))


def _print_row(n_el: int, med: dict, err: dict) -> None:
    print(f"  {n_el} elements: stepping OpenSees {med['os']['step_s']:.3f} s, ttbs "
          f"{med['tt']['step_s']:.3f} s (ratio {med['os']['step_s'] / med['tt']['step_s']:.1f}); "
          f"errors {err['os']:.2e}, {err['tt']:.2e}", flush=True)


def _opensees_version() -> str:
    from importlib.metadata import version

    return version("openseespy")


def coupled(repeat: int) -> None:
    import re

    ttbs_exe = Path(sys.executable).with_name("ttbs")
    cmd = [str(ttbs_exe)] if ttbs_exe.exists() else [sys.executable, "-m", "ttbs.cli"]
    walls, steps = [], []
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "peer-coupled.toml"
        path.write_text(COUPLED)
        for _ in range(repeat):
            t0 = time.perf_counter()
            out = subprocess.run([*cmd, "run", str(path), "--quiet"], capture_output=True,
                                 text=True, check=True)
            walls.append(time.perf_counter() - t0)
            m = re.search(r"(\d+) DOFs, (\d+) steps.*time stepping ([\d.]+) s", out.stdout)
            if m:
                steps.append(float(m.group(3)))
    print(f"\ncoupled case (four ICE3 coaches, one 32 m span, 294 m of track, 0.2 m rail "
          f"elements, {m.group(1) if m else '?'} DOFs, {m.group(2) if m else '?'} steps of "
          f"1e-4 s): `ttbs run` as a whole process {statistics.median(walls):.2f} s (median of "
          f"{repeat}: {', '.join(f'{w:.2f}' for w in walls)}), of which time stepping "
          f"{statistics.median(steps):.2f} s; target 5 s: "
          + ("met" if statistics.median(walls) <= 5.0 else "NOT met"))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="100,1000,10000")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-coupled", action="store_true")
    args = ap.parse_args()
    peer([int(s) for s in args.sizes.split(",")], args.repeat)
    if not args.no_coupled:
        coupled(args.repeat)


if __name__ == "__main__":
    main()
