"""The lateral Butterworth filter block: designed by scipy, checked against
the textbook filter and against Drake's own discretisation."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import DiscreteTimeApproximation
from pydrake.systems.primitives import LinearSystem

from helpers import Stepper
from runner_drake.core.filter import (LateralFilter, butterworth_state_space,
                                      discrete_butterworth)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_butterworth_minus_3db_at_cutoff(order):
    f = LateralFilter(1.67, order, 1e-3)
    assert abs(f.response(1e-4)) == pytest.approx(1.0, abs=1e-6)
    assert 20 * math.log10(abs(f.response(1.67))) == pytest.approx(-3.01, abs=0.05)
    # Roll-off of 20 n dB per decade well above cut-off.
    assert 20 * math.log10(abs(f.response(16.7))) == pytest.approx(-20 * order, abs=1.0)


def test_order_2_is_the_textbook_butterworth():
    """H(s) = wc^2 / (s^2 + sqrt(2) wc s + wc^2): the same poles and DC gain
    whatever the realisation."""
    A, B, C, D = butterworth_state_space(1.67, 2)
    wc = 2 * math.pi * 1.67
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)),
                               np.sort_complex(np.roots([1, math.sqrt(2) * wc, wc ** 2])))
    assert (-C @ np.linalg.solve(A, B) + D)[0, 0] == pytest.approx(1.0)


def test_step_response_equals_drakes_zero_order_hold_of_the_textbook_filter():
    """The block's steps against Drake's DiscreteTimeApproximation of the
    controllable canonical form A = [[0, 1], [-wc^2, -sqrt(2) wc]], B = [0, 1],
    C = [wc^2, 0]: the same filter, realised and discretised independently."""
    dt = 2e-3
    wc = 2 * math.pi * 1.67
    drake = DiscreteTimeApproximation(LinearSystem(
        [[0, 1], [-wc ** 2, -math.sqrt(2) * wc]], [[0], [1]], [[wc ** 2, 0]], [[0]]), dt)
    Ad, Bd, Cd = drake.A(), drake.B(), drake.C()
    x = np.zeros(2)
    block = Stepper(LateralFilter(1.67, 2, dt))
    for k in range(600):
        u = 1.0 if k >= 10 else 0.0
        x = Ad @ x + Bd[:, 0] * u
        block.step(k * dt, lateral_acc=u)
        assert block.output("lateral_acc_filtered")[0] == pytest.approx(
            (Cd @ x)[0], abs=1e-12)
    # A step settles to 1 with the 2nd-order Butterworth's 4.3 % overshoot.
    assert block.output("lateral_acc_filtered")[0] == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("implementation", ["diagram", "fused"])
@pytest.mark.parametrize("period,order,cutoff", [(0.002, 2, 1.67), (0.004, 3, 2.5)])
def test_the_built_diagrams_filter_has_the_configured_cutoff_and_order(
        implementation, period, order, cutoff):
    """The filter each shell runs: scipy's analog Butterworth of the
    configured order and cut-off, zero-order-hold discretised at the
    controller period, compared by frequency response."""
    from scipy import signal
    from runner_drake.config import Scenario, with_overrides
    from runner_drake.systems.diagram import build_diagram
    s = with_overrides(Scenario(), **{
        "simulation.implementation": implementation, "simulation.controller_period": period,
        "sensing.lateral_filter_order": order, "sensing.lateral_filter_cutoff_hz": cutoff})
    f = build_diagram(s).blocks["lateral_acc_filter"]
    assert f.period == period
    assert f.A.shape == (order, order)
    b, a = signal.butter(order, 2 * math.pi * cutoff, analog=True)
    bd, ad, _ = signal.cont2discrete((b, a), period, method="zoh")
    freqs = np.array([0.1, 1.0, cutoff, 5.0, 20.0])
    _, expected = signal.freqz(bd.ravel(), ad, worN=freqs, fs=1.0 / period)
    np.testing.assert_allclose([f.response(x) for x in freqs], expected, rtol=1e-8, atol=1e-12)


def test_the_default_filter_is_the_papers_second_order_at_the_walking_frequency():
    """"The acceleration is filtered with low-pass Butterworth filter with
    the frequency of 1.67Hz (the same as walking frequency)"; the order,
    which the paper does not give, is 2. The block the default scenario
    builds: -3 dB at 1 / T, -40 dB a decade above it, unit gain at DC, at
    the controller period."""
    from runner_drake.config import Scenario
    from runner_drake.core.blocks import controller_period, lateral_filter
    s = Scenario()
    f = lateral_filter(s)
    walking = 1.0 / s.cpg.gait_period
    assert walking == pytest.approx(1.67, abs=0.01)
    assert f.A.shape == (2, 2) and f.period == controller_period(s)
    assert abs(f.response(1e-4)) == pytest.approx(1.0, abs=1e-6)
    assert 20 * math.log10(abs(f.response(walking))) == pytest.approx(-3.01, abs=0.05)
    assert 20 * math.log10(abs(f.response(10 * walking))) == pytest.approx(-40.0, abs=1.0)


def test_the_design_solves_on_one_blas_thread_and_hands_out_copies(monkeypatch, tmp_path):
    """cont2discrete runs with every BLAS limited to one thread (a woken
    OpenBLAS pool spins beside the simulation), gives scipy's own result
    bit for bit, once a process for each filter, and each caller gets
    arrays of its own."""
    from scipy import signal
    from threadpoolctl import threadpool_info

    from runner_drake.core import filter as filter_module

    threads, calls = [], []
    real = signal.cont2discrete

    def spy(*args, **kwargs):
        calls.append(args)
        threads.extend(i["num_threads"] for i in threadpool_info()
                       if i["user_api"] == "blas")
        return real(*args, **kwargs)

    monkeypatch.setattr(signal, "cont2discrete", spy)
    monkeypatch.setattr(filter_module, "DESIGN_FILE", tmp_path / "designs.json")
    filter_module._zoh_design.cache_clear()
    first = discrete_butterworth(1.3, 3, 0.004)
    second = discrete_butterworth(1.3, 3, 0.004)
    assert len(calls) == 1 and threads and set(threads) == {1}
    expected = real(butterworth_state_space(1.3, 3), 0.004, method="zoh")[:4]
    for mine, again, theirs in zip(first, second, expected):
        assert np.array_equal(mine, theirs) and np.array_equal(again, theirs)
    first[0][0, 0] = 99.0
    assert discrete_butterworth(1.3, 3, 0.004)[0][0, 0] == expected[0][0, 0]
    filter_module._zoh_design.cache_clear()


def test_a_design_is_read_back_from_its_file_bit_for_bit(monkeypatch, tmp_path):
    """The next process reads the design an earlier one wrote (scipy.signal
    not imported, nothing designed), the same bits, shapes and dtype."""
    from runner_drake.core import filter as filter_module
    monkeypatch.setattr(filter_module, "DESIGN_FILE", tmp_path / "designs.json")
    filter_module._zoh_design.cache_clear()
    designed = discrete_butterworth(2.3, 3, 0.0025)
    assert (tmp_path / "designs.json").is_file()
    filter_module._zoh_design.cache_clear()        # as in a new process

    def no_design(*args):
        raise AssertionError("designed again")
    monkeypatch.setattr(filter_module, "butterworth_state_space", no_design)
    read = discrete_butterworth(2.3, 3, 0.0025)
    for a, b in zip(designed, read):
        assert a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
    filter_module._zoh_design.cache_clear()
    other = tmp_path / "other.json"                 # another filter is designed afresh
    monkeypatch.setattr(filter_module, "DESIGN_FILE", other)
    with pytest.raises(AssertionError, match="designed again"):
        discrete_butterworth(2.3, 3, 0.0025)
    filter_module._zoh_design.cache_clear()
