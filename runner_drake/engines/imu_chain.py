"""The IMU's sampling chain without Drake: noise, bias, sample-and-hold and
latency, for an engine whose sensors are read in a Python loop.

It reproduces, sample for sample, what systems/sensors.add_imu builds of
Drake's systems (tests/test_mujoco.py runs both on the same signal):

* a measurement m_j is taken at each sample time t_j = j T (T =
  ``sensing.imu_period``), with Gaussian white noise (sigma per axis, a new
  draw each sample) and a constant bias added;
* a ZeroOrderHold updates at t_j from the state before the update, so at
  t_j a reader sees the sample taken at t_(j-1) (zero before the first);
* a DiscreteTimeDelay of L steps of length s (systems.sensors.latency_line)
  shifts in the hold's output at each of its updates; a reader at time t
  sees the hold's output of L + 1 updates before (measured on Drake 1.51:
  tests/test_mujoco.py), the last sample taken strictly before t - (L + 1)
  s (zero before the first). With the default 500 Hz and 5 ms (L = 2, s = 2
  ms) the estimator at t reads the sample of t - 8 ms.

The noise is drawn from numpy's generators seeded by ``sensing.seed``:
the same model as Drake's RandomSource, not the same draws.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.compiled import compiled
from ..systems.sensors import latency_line


def channel_sample(times, values, counter, noise, bias, t, measurement):
    """Stores the sample of time ``t`` of ``measurement`` (3) in the ring
    (``times``, ``values``), with the next row of ``noise`` (pre-drawn,
    sigma-scaled; none when it has no rows) and ``bias`` added.
    ``counter``: [samples taken, noise rows used]."""
    keep = times.shape[0]
    slot = counter[0] % keep
    noisy = noise.shape[0] > 0
    row = counter[1] % noise.shape[0] if noisy else 0
    for i in range(3):
        value = measurement[i] + bias
        if noisy:
            value += noise[row, i]
        values[slot, i] = value
    if noisy:
        counter[1] += 1
    times[slot] = t
    counter[0] += 1


channel_sample = compiled(channel_sample)


def channel_read(times, values, counter, t, delay, period, out):
    """Writes into ``out`` (3) what a reader sees at ``t``: the last sample
    taken strictly before t - ``delay``, zero before the first."""
    limit = t - delay - 1e-9 * period
    keep = times.shape[0]
    n = min(counter[0], keep)
    for back in range(1, n + 1):
        slot = (counter[0] - back) % keep
        if times[slot] < limit:
            for i in range(3):
                out[i] = values[slot, i]
            return
    for i in range(3):
        out[i] = 0.0


channel_read = compiled(channel_read)


class SampledChannel:
    """One three-axis channel of the chain (the accelerometer's or the
    gyro's): its ring of samples and its noise, drawn ``capacity`` samples
    ahead (more when those are used: the same stream)."""

    def __init__(self, period: float, latency: float, sigma: float, bias: float, rng,
                 capacity: int = 1024):
        self.period = period
        self.sigma = sigma
        self.bias = float(bias)
        self.rng = rng
        if latency > 0:
            step, lag = latency_line(period, latency)
            self.delay = step * (lag + 1)
        else:
            self.delay = 0.0
        # Samples kept: enough to cover the delay and the hold.
        keep = int(math.ceil(self.delay / period)) + 3
        self.times = np.full(keep, -np.inf)
        self.values = np.zeros((keep, 3))
        self.counter = np.zeros(2, dtype=np.int64)
        self.noise = (sigma * rng.standard_normal((max(1, int(capacity)), 3)) if sigma > 0
                      else np.zeros((0, 3)))

    def reserve(self, rows: int = 1) -> None:
        """Makes sure the next ``rows`` samples have their noise drawn
        (drawing on in the same stream; the compiled step samples without
        drawing, so its caller reserves ahead)."""
        left = len(self.noise) - self.counter[1]
        if self.sigma > 0 and left < rows:
            more = self.sigma * self.rng.standard_normal((max(rows, 1024), 3))
            self.noise = np.concatenate([self.noise[self.counter[1]:], more])
            self.counter[1] = 0

    def sample(self, t: float, measurement) -> None:
        """Takes the sample of time ``t`` (s) of ``measurement`` (3): after
        :meth:`read` at t, as Drake updates the hold from the state before."""
        self.reserve()
        channel_sample(self.times, self.values, self.counter, self.noise, self.bias, float(t),
                       np.ascontiguousarray(measurement, dtype=float))

    def read(self, t: float) -> np.ndarray:
        """What the estimator reads at time ``t`` (s)."""
        out = np.empty(3)
        channel_read(self.times, self.values, self.counter, float(t), self.delay,
                     self.period, out)
        return out


class ImuChain:
    """The accelerometer's and the gyro's channels of ``sensing`` (a
    SensingConfig), each with its own generator seeded by ``sensing.seed``
    and its noise drawn ``capacity`` samples ahead: :meth:`read` at a sample
    time before :meth:`sample` there."""

    def __init__(self, sensing, capacity: int = 1024):
        period = sensing.imu_period
        self.accel = SampledChannel(period, sensing.latency, sensing.accel_noise,
                                    sensing.accel_bias,
                                    np.random.default_rng([sensing.seed, 0]), capacity)
        self.gyro = SampledChannel(period, sensing.latency, sensing.gyro_noise, 0.0,
                                   np.random.default_rng([sensing.seed, 1]), capacity)

    def read(self, t: float) -> tuple:
        """(specific force (3, m/s^2), body rate (3, rad/s)) read at ``t``."""
        return self.accel.read(t), self.gyro.read(t)

    def reserve(self, rows: int = 1) -> None:
        self.accel.reserve(rows)
        self.gyro.reserve(rows)

    def sample(self, t: float, specific_force, body_rate) -> None:
        self.accel.sample(t, specific_force)
        self.gyro.sample(t, body_rate)
