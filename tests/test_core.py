"""The core package: Drake-free, named layouts, one block interface."""

import subprocess
import sys

import numpy as np
import pytest

from runner_drake.core.block import ALL, Block, Inputs
from runner_drake.core.layout import Layout


def test_the_core_imports_no_drake():
    """Every core module imports without pydrake (a fresh interpreter)."""
    code = ("import sys, runner_drake.core.blocks, runner_drake.core.planner, "
            "runner_drake.core.lipm, runner_drake.core.filter; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'pydrake'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_layout_names_its_parts():
    L = Layout(active=1, direction=1, hip_y=4)
    assert L.size == 6 and L.names == ("active", "direction", "hip_y")
    assert L.hip_y == slice(2, 6) and L["active"] == slice(0, 1)
    assert L.index("direction") == 1 and L.width("hip_y") == 4
    np.testing.assert_array_equal(L.pack(direction=-1.0, hip_y=[1, 2, 3, 4]),
                                  [0, -1, 1, 2, 3, 4])
    with pytest.raises(ValueError, match="4 elements"):
        L.index("hip_y")
    with pytest.raises(ValueError, match="reserved"):
        Layout(size=2)
    with pytest.raises(AttributeError):
        L.nothing


def test_every_block_kind_has_its_method():
    class Counter(Block):
        name = "counter"
        inputs = {"u": 1}
        layout = Layout(count=1)
        memory0 = np.zeros(1)
        period = 0.1

        def __init__(self):
            self.outputs = {}

        def step(self, memory, t, inputs):
            return memory + inputs.get("u"), ALL

    memory, what = Counter().step(np.zeros(1), 0.0, Inputs(u=2.0))
    assert memory[0] == 2.0 and what == ALL
    with pytest.raises(NotImplementedError, match="not a continuous block"):
        Counter().derivatives(np.zeros(1), Inputs())
    assert Inputs(u=1.0).get("v") is None
