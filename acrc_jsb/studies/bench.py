"""``acrc-jsb bench``: costs measured side by side in one process, interleaved repeats, medians.

1. a raw JSBSim ``run()`` step of the UAV, no Python work around it;
2. a closed-loop step with the baseline alone, with baseline + ACRC and with baseline + network
   (everything a run does per step, logging included);
3. each adaptive element alone, one evaluation plus one update, at its default size, called
   through its methods from Python and inside a compiled loop;
4. cost against size, Chebyshev order 1-10 and network hidden size 5-40, with each size's case-1
   and case-2 altitude-error RMS;
5. a whole ``acrc-jsb run --scenario case2``, split into simulation, writing and plotting;
6. sweep throughput: cells per second with 1 and 2 Dask workers, and the parallel efficiency.

Only ratios of times taken in the same run mean anything; the absolute numbers belong to the
machine. Nothing here is asserted by a test: tests check correctness, never wall time.
"""
from __future__ import annotations

import dataclasses
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from ..control.acrc import acrc_evaluate, acrc_update
from ..control.jit import COMPILED, MODE, njit
from ..control.network import nn_evaluate, nn_update
from ..outputs import results
from . import runner, scenario
from ..sim.jsbsim_adapter import Simulator
from ..outputs.metrics import summarize
from .timing import interleaved


def _per_step(sc, controller, dp, long_s):
    """Seconds per closed-loop step: the fixed-rate loop's own time over its steps (the model's
    loading and the trim, which a flight also pays once, left out: they would drown the step)."""
    s = dataclasses.replace(sc, duration_s=long_s)

    def run():
        r = runner.fly(s, controller, dp=dp)
        return r.loop_time_s / max(r.loop_steps, 1)
    return run


def closed_loop_costs(repeats=7, long_s=20.0):
    sc = scenario.load("case2")
    dp = runner.design_point(sc)
    sim = Simulator(sc.aircraft, sc.aircraft_dir, sc.dt_s)
    sim.trim(sc.initial.altitude_m, sc.initial.speed_kmh)
    n_raw = int(long_s * sc.sim_hz)
    fdm_run = sim.fdm.run

    def raw():
        t0 = time.perf_counter()
        for _ in range(n_raw):
            fdm_run()
        return (time.perf_counter() - t0) / n_raw

    samples = {k: [] for k in ("raw", "baseline", "acrc", "nn")}
    runs = {c: _per_step(sc, c, dp, long_s) for c in ("baseline", "acrc", "nn")}
    for run in runs.values():           # warm-up (and numba compilation)
        run()
    for _ in range(repeats):            # interleaved: each repeat times everything once
        samples["raw"].append(raw())
        for c, run in runs.items():
            samples[c].append(run())
    return {k: float(np.median(v)) for k, v in samples.items()}


def make_elements(order=None, hidden=None):
    """The two elements at their defaults (or the given size), on the paper's inputs."""
    from ..control.element import make

    return (make("acrc", {} if order is None else {"order": order}, source="bench"),
            make("nn", {} if hidden is None else {"hidden": hidden}, source="bench"))


@njit
def repeat_acrc(n, el, x, s, active, u, dt):
    """n evaluations + updates of the Chebyshev element in compiled code, without call overhead."""
    acc = 0.0
    for _ in range(n):
        acrc_evaluate(el, x, u)
        acc += acrc_update(el, s, active, dt)
    return acc


@njit
def repeat_nn(n, el, x, s, active, u, dt):
    """n evaluations + updates of the network element in compiled code."""
    acc = 0.0
    for _ in range(n):
        nn_evaluate(el, x, u)
        acc += nn_update(el, s, active, dt)
    return acc


def element_costs(calls=2000, repeats=15, order=None, hidden=None):
    """Seconds per evaluate + update: ``chebyshev_called`` and ``network_called`` through the
    elements' methods from Python (what a Python harness pays per call), and, where compiled,
    ``chebyshev_inner`` and ``network_inner`` inside a compiled loop (the element's own cost, as
    a flight computer running compiled code would pay it, and as the paper's Simulink profiler
    timed its modules)."""
    x = np.array([28.0, 0.05])
    s = np.array([1e-3, -1e-4])
    active = np.ones(2)
    cheb, net = make_elements(order, hidden)

    def c():
        cheb.evaluate(x)
        cheb.update(s, 0.01, active)

    def n():
        net.evaluate(x)
        net.update(s, 0.01, active)
    out = {f"{k}_called": v for k, v in interleaved({"chebyshev": c, "network": n}, calls=calls,
                                                    repeats=repeats).items()}
    if COMPILED:
        inner = 5000            # one sample: 5000 evaluations + updates, about 1 ms
        cheb, net = make_elements(order, hidden)
        u = np.zeros(2)
        ca, na = np.asarray(cheb.record), np.asarray(net.record)

        def ci():
            repeat_acrc(inner, ca, x, s, active, u, 0.01)

        def ni():
            repeat_nn(inner, na, x, s, active, u, 0.01)
        t = interleaved({"chebyshev_inner": ci, "network_inner": ni}, calls=1, repeats=max(25, repeats * 2))
        out.update({k: v / inner for k, v in t.items()})
    return out


def size_sweep(orders, hiddens, calls, repeats):
    cases = {c: scenario.load(c) for c in ("case1", "case2")}
    dps = {c: runner.design_point(sc) for c, sc in cases.items()}
    rows = []

    def rms(kind, key, value):
        out = {}
        for c, sc in cases.items():
            st = {k: dict(v) for k, v in sc.settings.items()}
            st[kind][key] = value
            r = runner.fly(dataclasses.replace(sc, settings=st), kind, dp=dps[c])
            out[c] = summarize(r.timeseries)["altitude_error_rms_m"]
        return out

    tag = "inner" if COMPILED else "called"
    for n in orders:
        cost = element_costs(calls, repeats, order=n)
        r = rms("acrc", "order", n)
        rows.append({"element": "chebyshev", "size": n, "parameters": (1 + 2 * n) * 2,
                     "cost_us": cost[f"chebyshev_{tag}"] * 1e6, "case1_rms_m": r["case1"], "case2_rms_m": r["case2"]})
    for h in hiddens:
        cost = element_costs(calls, repeats, hidden=h)
        r = rms("nn", "hidden", h)
        rows.append({"element": "network", "size": h, "parameters": 3 * h + (h + 1) * 2,
                     "cost_us": cost[f"network_{tag}"] * 1e6, "case1_rms_m": r["case1"], "case2_rms_m": r["case2"]})
    return rows


def whole_run(plots=True):
    sc = scenario.load("case2")
    t0 = time.perf_counter()
    dp = runner.design_point(sc)
    runs = [runner.fly(sc, c, dp=dp) for c in sc.controllers]
    t1 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "case2"
        results.write_run(out, sc, runs, plots=False)
        t2 = time.perf_counter()
        if plots:
            from ..outputs import plotting

            plotting.save_all({r.controller: r.timeseries for r in runs}, out, sc.name)
        t3 = time.perf_counter()
    return {"simulation_s": t1 - t0, "writing_s": t2 - t1, "plotting_s": t3 - t2}


def sweep_throughput(quick=False):
    """Cells per second of a sweep with 1 and 2 local Dask workers, and the parallel efficiency.

    The cluster is started and every worker warmed up (imports, compiled kernels, the design
    point) before the clock starts: what is timed is the cells themselves.
    """
    from dask.distributed import Client, wait

    from . import sweep, tasks

    src = scenario.load("case1").source
    alts = [500.0, 1000.0, 1500.0] if quick else [400.0, 800.0, 1200.0, 1600.0, 2000.0, 2400.0]
    cells = sweep.cells(alts, [100.0, 115.0], ["acrc"], 1)
    out = {}
    for n in (1, 2):
        with tasks.local_cluster(n, silence_logs=40) as cluster, Client(cluster) as client:
            warm = [client.submit(sweep.run_cell, src, None, None, dict(c, key=f"warm{i}"), pure=False)
                    for i, c in enumerate(cells[:2 * n])]
            wait(warm)
            t0 = time.perf_counter()
            futs = [client.submit(sweep.run_cell, src, None, None, c, pure=False) for c in cells]
            wait(futs)
            out[n] = len(cells) / (time.perf_counter() - t0)
    return {"cells": len(cells), "cells_per_s_1_worker": out[1], "cells_per_s_2_workers": out[2],
            "parallel_efficiency": out[2] / (2 * out[1])}


def run(quick=False):
    reps = 3 if quick else 9
    calls = 300 if quick else 3000
    loop = closed_loop_costs(repeats=reps, long_s=5.0 if quick else 20.0)
    elements = element_costs(calls=calls, repeats=reps * 2)
    sweep = size_sweep((1, 5, 10) if quick else range(1, 11), (5, 40) if quick else (5, 10, 20, 40), calls, reps)
    whole = whole_run()
    par = sweep_throughput(quick)
    tag = "inner" if COMPILED else "called"
    ratios = {
        "closed_loop_baseline_over_raw": loop["baseline"] / loop["raw"],
        "closed_loop_acrc_over_raw": loop["acrc"] / loop["raw"],
        "closed_loop_nn_over_raw": loop["nn"] / loop["raw"],
        "nn_element_over_chebyshev_element": elements[f"network_{tag}"] / elements[f"chebyshev_{tag}"],
        "nn_element_over_chebyshev_element_called_from_python": elements["network_called"] / elements["chebyshev_called"],
        "sweep_parallel_efficiency_2_workers": par["parallel_efficiency"],
    }
    return {
        "machine": {"python": platform.python_version(), "platform": platform.platform(),
                    "processor": platform.processor() or platform.machine(),
                    "kernels": MODE, "cores": os.cpu_count(), "quick": quick},
        "closed_loop_step_us": {k: v * 1e6 for k, v in loop.items()},
        "element_us": {k: v * 1e6 for k, v in elements.items()},
        "size_sweep": sweep,
        "whole_run_case2": whole,
        "sweep": par,
        "ratios": ratios,
    }


def table(doc):
    lines = [f"machine: {doc['machine']['processor']}, Python {doc['machine']['python']}, "
             f"{doc['machine']['cores']} cores, kernels: {doc['machine']['kernels']}"
             f"{' (quick)' if doc['machine']['quick'] else ''}", ""]
    lines.append("closed-loop step (median, us): " + ", ".join(f"{k} {v:.2f}" for k, v in doc["closed_loop_step_us"].items()))
    lines.append("element, one evaluation + one update (median, us): "
                 + ", ".join(f"{k} {v:.2f}" for k, v in doc["element_us"].items()))
    lines.append("")
    lines.append(f"{'element':10s} {'size':>4s} {'params':>6s} {'cost us':>8s} {'case1 RMS m':>12s} {'case2 RMS m':>12s}")
    for r in doc["size_sweep"]:
        lines.append(f"{r['element']:10s} {r['size']:4d} {r['parameters']:6d} {r['cost_us']:8.2f} "
                     f"{r['case1_rms_m']:12.3f} {r['case2_rms_m']:12.3f}")
    w = doc["whole_run_case2"]
    lines.append("")
    lines.append(f"acrc-jsb run --scenario case2: simulation {w['simulation_s']:.2f} s, writing {w['writing_s']:.2f} s, "
                 f"plotting {w['plotting_s']:.2f} s")
    p = doc["sweep"]
    lines.append(f"sweep of {p['cells']} case-1 cells: {p['cells_per_s_1_worker']:.2f} cells/s with 1 worker, "
                 f"{p['cells_per_s_2_workers']:.2f} with 2; parallel efficiency {p['parallel_efficiency']:.2f}")
    lines.append("")
    lines.append("ratios:")
    for k, v in doc["ratios"].items():
        lines.append(f"  {k:55s} {v:6.2f}")
    return "\n".join(lines)


def write_json(doc, path):
    from ..outputs.results import write_json as strict_json

    strict_json(path, doc)
