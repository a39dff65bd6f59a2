"""The Butterworth low-pass of the lateral acceleration (paper Section V-C:
"the lateral acceleration signal is filtered by a Butterworth filter whose
cut-off frequency is the walking frequency").

The continuous filter is designed by scipy.signal.butter in zero-pole-gain
form (the paper gives
the cut-off, 1.67 Hz, and no order; order 2 by default) and discretised by
a zero-order hold at the controller period (scipy.signal.cont2discrete):
    x[k+1] = A_d x[k] + B_d u[k],   y[k] = C_d x[k].
"""

from __future__ import annotations

import functools
import json
import math
import os

import numpy as np
from threadpoolctl import threadpool_limits

from ..errors import ConfigError
from .block import ALL, Block, Output
from .compiled import CACHE_DIR, compiled
from .layout import Layout

#: The designs made (cutoff, order, period -> A_d, B_d, C_d, D_d, exactly, as
#: float.hex), kept beside the compiled kernels: importing scipy.signal to
#: design a filter takes about 1 s, the first part of every process that
#: builds a controller with the reflex.
DESIGN_FILE = CACHE_DIR.parent / "butterworth_designs.json"


def butterworth_state_space(cutoff_hz: float, order: int):
    """The continuous Butterworth low-pass (unit DC gain) at ``cutoff_hz``
    (Hz) as (A, B, C, D), from scipy.signal.butter (zeros, poles, gain)
    realised by scipy.signal.zpk2ss."""
    if not cutoff_hz > 0 or order < 1:
        raise ConfigError(f"a Butterworth filter needs a cut-off > 0 and order >= 1, "
                          f"got {cutoff_hz!r} Hz, order {order!r}")
    from scipy import signal
    z, p, k = signal.butter(order, 2.0 * math.pi * cutoff_hz, btype="low",
                            analog=True, output="zpk")
    return signal.zpk2ss(z, p, k)


def discrete_butterworth(cutoff_hz: float, order: int, period: float):
    """(A_d, B_d, C_d, D_d): the filter zero-order-hold discretised at
    ``period`` (s). D_d is 0 (the Butterworth low-pass is strictly proper).
    The arrays are the caller's own (a copy of the process's one design)."""
    return tuple(np.array(m, copy=True) for m in
                 _zoh_design(float(cutoff_hz), int(order), float(period)))


@functools.lru_cache(maxsize=32)
def _zoh_design(cutoff_hz: float, order: int, period: float):
    """The discretisation, once a process for each filter. The matrix
    exponential inside cont2discrete solves with OpenBLAS, which hands even
    an order-2 system's solve to its thread pool; the woken threads then
    spin for about 0.1 s, taking that much of a core from the simulation
    built next, or from a batch's other process. One thread solves the
    same, bit for bit. Each design is read from DESIGN_FILE when an earlier
    process made it (under the same scipy and numpy versions)."""
    import scipy
    key = f"scipy {scipy.__version__} numpy {np.__version__} {cutoff_hz!r} {order} {period!r}"
    designs = _read_designs()
    if key in designs:
        return tuple(np.array([float.fromhex(v) for v in flat]).reshape(shape)
                     for shape, flat in designs[key])
    from scipy import signal
    A, B, C, D = butterworth_state_space(cutoff_hz, order)
    with threadpool_limits(limits=1, user_api="blas"):
        Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, D), period, method="zoh")
    designs[key] = [(list(m.shape), [float(v).hex() for v in np.ravel(m)])
                    for m in (Ad, Bd, Cd, Dd)]
    try:
        tmp = DESIGN_FILE.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(designs, indent=0))
        tmp.replace(DESIGN_FILE)
    except OSError:
        pass                                # a read-only cache: designed again next time
    return Ad, Bd, Cd, Dd


def _read_designs() -> dict:
    try:
        return json.loads(DESIGN_FILE.read_text())
    except (OSError, ValueError):
        return {}


def filter_step(A, B, C, x, u, x_next):
    """One step x_next = A x + B u; returns y = C x_next (the output after
    the update, as a discrete LinearSystem's output reads then)."""
    n = x.shape[0]
    for i in range(n):
        v = 0.0
        for j in range(n):
            v += A[i, j] * x[j]
        x_next[i] = v + B[i] * u
    y = 0.0
    for i in range(n):
        y += C[i] * x_next[i]
    return y


filter_step = compiled(filter_step)


class LateralFilter(Block):
    """The discretised Butterworth filter as a discrete block.

    Input: lateral_acc (1, m/s^2): the IMU's lateral acceleration, positive
        to the robot's right.
    Memory: ``state`` (order): the filter state (units of the input);
        ``output`` (1): y = C_d x of that state.
    Output: lateral_acc_filtered (1, m/s^2): y.
    """

    name = "lateral_acc_filter"
    inputs = {"lateral_acc": 1}

    def __init__(self, cutoff_hz: float, order: int, period: float):
        Ad, Bd, Cd, Dd = discrete_butterworth(cutoff_hz, order, period)
        if np.any(Dd != 0.0):
            raise ConfigError("sensing: the lateral filter must be strictly proper (D = 0)")
        self.A = np.ascontiguousarray(Ad)
        self.B = np.ascontiguousarray(Bd[:, 0])
        self.C = np.ascontiguousarray(Cd[0])
        self.period = period
        L = self.layout = Layout(state=order, output=1)
        self.memory0 = np.zeros(L.size)
        self.outputs = {"lateral_acc_filtered": Output(
            1, lambda m: m[L.output], "filtered lateral acceleration (m/s^2)")}

    def step(self, memory, t, inputs):
        L = self.layout
        new = np.empty(L.size)
        new[L.output] = filter_step(self.A, self.B, self.C,
                                    np.ascontiguousarray(memory[L.state], dtype=float),
                                    float(inputs.get("lateral_acc")[0]), new[L.state])
        return new, ALL

    def response(self, frequency_hz: float) -> complex:
        """The discrete filter's frequency response at ``frequency_hz``."""
        z = np.exp(1j * 2.0 * math.pi * frequency_hz * self.period)
        n = len(self.B)
        return complex(self.C @ np.linalg.solve(z * np.eye(n) - self.A, self.B))
