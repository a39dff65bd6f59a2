"""Outputs that are discrete state: no Python runs when they are read.

A discrete system here keeps its working memory in one discrete-state group
and copies each output's value into a group of its own at every update;
``DeclareStateOutputPort`` then serves the output from C++. Reading such an
output (every plant step, every log sample) costs no Python callback, which
is most of what a Python controller costs beside the plant
(``benchmarks/``).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector


class StateOutputs:
    """The output groups of one system: name -> (DiscreteStateIndex, function
    of the memory vector giving the output)."""

    def __init__(self, system, memory_index, outputs: dict, memory0):
        self.groups = {}
        for name, (size, fn) in outputs.items():
            value0 = np.asarray(fn(np.asarray(memory0, float)), float).reshape(size)
            index = system.DeclareDiscreteState(BasicVector(value0))
            system.DeclareStateOutputPort(name, index)
            self.groups[name] = (index, fn)
        self.memory_index = memory_index

    def write_memory(self, discrete_state, memory) -> None:
        """Stores ``memory`` only: the outputs keep their values (the update
        starts from a copy of the current state)."""
        discrete_state.get_mutable_vector(self.memory_index).SetFromVector(memory)

    def write(self, discrete_state, memory) -> None:
        """Stores ``memory`` and every output derived from it."""
        discrete_state.get_mutable_vector(self.memory_index).SetFromVector(memory)
        for index, fn in self.groups.values():
            discrete_state.get_mutable_vector(index).SetFromVector(
                np.atleast_1d(fn(memory)))
