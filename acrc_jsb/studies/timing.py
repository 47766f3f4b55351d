"""Side-by-side timing: interleaved repeats and medians, so that ratios hold on a noisy machine.

Used by the benchmarks (:mod:`acrc_jsb.studies.bench`), and through them by ``acrc-jsb reproduce`` for the
paper's computation claim (its Table 2 times the function approximation modules alone).
"""
from __future__ import annotations

import time

import numpy as np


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
