"""Side-by-side timing: interleaved repeats and medians, so that ratios hold on a noisy machine.

Used by ``acrc-jsb reproduce`` for the paper's computation claim (its Table 2 times the function
approximation modules alone) and by the benchmarks.
"""
from __future__ import annotations

import time

import numpy as np

from . import adaptive as AD


def element_step(approx, inputs, s, dt=0.01, mask=None):
    """One evaluation plus one update of an approximator, the unit the paper's Table 2 times."""
    mask = np.ones(2) if mask is None else mask

    def step():
        approx.evaluate(inputs)
        approx.update(s, dt, mask)

    return step


def interleaved(funcs, calls=2000, repeats=15):
    """Median seconds per call of each function, repeats interleaved across the functions."""
    samples = {name: [] for name in funcs}
    for name, f in funcs.items():      # warm-up
        for _ in range(min(calls, 200)):
            f()
    for _ in range(repeats):
        for name, f in funcs.items():
            t0 = time.perf_counter()
            for _ in range(calls):
                f()
            samples[name].append((time.perf_counter() - t0) / calls)
    return {name: float(np.median(v)) for name, v in samples.items()}


def default_elements(acrc_settings=None, nn_settings=None):
    """The two approximators at their default sizes (both channels active, the paper's layout)."""
    cfg_c = AD.chebyshev_settings("defaults", dict(acrc_settings or {}))
    cfg_n = AD.network_settings("defaults", dict(nn_settings or {}))
    return AD.ChebyshevApproximator(cfg_c), AD.NetworkApproximator(cfg_n)


def element_costs(calls=2000, repeats=15, acrc_settings=None, nn_settings=None):
    """Seconds per evaluate+update of the Chebyshev and network elements, measured side by side."""
    cheb, net = default_elements(acrc_settings, nn_settings)
    x = np.array([28.0, 0.05])
    s = np.array([1e-3, -1e-4])
    return interleaved({"chebyshev": element_step(cheb, x, s), "network": element_step(net, x, s)},
                       calls=calls, repeats=repeats)
