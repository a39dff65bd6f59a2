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

from ..systems.sensors import latency_line


class SampledChannel:
    """One three-axis channel of the chain (the accelerometer's or the gyro's)."""

    #: Noise drawn ahead, samples at a time.
    CHUNK = 1024

    def __init__(self, period: float, latency: float, sigma: float, bias: float, rng):
        self.period = period
        self.sigma = sigma
        self.bias = bias
        self.rng = rng
        if latency > 0:
            step, lag = latency_line(period, latency)
            self.delay = step * (lag + 1)
        else:
            self.delay = 0.0
        # Samples kept (a ring): enough to cover the delay and the hold.
        self._keep = int(math.ceil(self.delay / period)) + 3
        self._times = np.full(self._keep, -np.inf)
        self._values = np.zeros((self._keep, 3))
        self._count = 0
        self._noise = np.zeros((0, 3))
        self._used = 0

    def sample(self, t: float, measurement) -> None:
        """Takes the sample of time ``t`` (s) of ``measurement`` (3): after
        :meth:`read` at t, as Drake updates the hold from the state before."""
        slot = self._count % self._keep
        value = self._values[slot]
        value[:] = measurement
        if self.sigma > 0:
            if self._used == len(self._noise):
                self._noise = self.sigma * self.rng.standard_normal((self.CHUNK, 3))
                self._used = 0
            value += self._noise[self._used]
            self._used += 1
        if self.bias != 0:
            value += self.bias
        self._times[slot] = t
        self._count += 1

    def read(self, t: float) -> np.ndarray:
        """What the estimator reads at time ``t`` (s): the last sample taken
        strictly before t - delay, zero before the first."""
        limit = t - self.delay - 1e-9 * self.period
        for back in range(1, min(self._count, self._keep) + 1):
            slot = (self._count - back) % self._keep
            if self._times[slot] < limit:
                return self._values[slot].copy()
        return np.zeros(3)


class ImuChain:
    """The accelerometer's and the gyro's channels of ``sensing`` (a
    SensingConfig), each with its own generator seeded by ``sensing.seed``:
    :meth:`read` at a sample time before :meth:`sample` there."""

    def __init__(self, sensing):
        period = sensing.imu_period
        self.accel = SampledChannel(period, sensing.latency, sensing.accel_noise,
                                    sensing.accel_bias,
                                    np.random.default_rng([sensing.seed, 0]))
        self.gyro = SampledChannel(period, sensing.latency, sensing.gyro_noise, 0.0,
                                   np.random.default_rng([sensing.seed, 1]))

    def read(self, t: float) -> tuple:
        """(specific force (3, m/s^2), body rate (3, rad/s)) read at ``t``."""
        return self.accel.read(t), self.gyro.read(t)

    def sample(self, t: float, specific_force, body_rate) -> None:
        self.accel.sample(t, specific_force)
        self.gyro.sample(t, body_rate)
