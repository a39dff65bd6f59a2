"""The joint encoders' rule: what a robot reads of its joints.

Each sample quantises every joint position to its encoder's resolution and
differences it with the previous sample for the velocity:

    q_k = round(q / r) r   (r = 0: exact),      v_k = (q_k - q_{k-1}) / T,

with T the sample period. systems/sensors.py's JointEncoders runs it as a
sensor of its own (the block diagram); the fused controller runs it in its
tick (sensing.mode: onboard).
"""

from __future__ import annotations

import numpy as np

from .compiled import compiled


def quantise(q, resolution):
    """Each position rounded to its joint's resolution (0: exact)."""
    out = np.empty_like(q)
    for i in range(q.shape[0]):
        r = resolution[i]
        out[i] = np.rint(q[i] / r) * r if r > 0.0 else q[i]
    return out


quantise = compiled(quantise)


def encoder_sample(previous, q, resolution, period):
    """[q_k; v_k] (2 nj) from the shaft positions ``q`` (nj) and the previous
    sample ``previous`` ([q_{k-1}; v_{k-1}])."""
    nj = q.shape[0]
    out = np.empty(2 * nj)
    quantised = quantise(q, resolution)
    for i in range(nj):
        out[i] = quantised[i]
        out[nj + i] = (quantised[i] - previous[i]) / period
    return out


encoder_sample = compiled(encoder_sample)
