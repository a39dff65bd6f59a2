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

#: What a system's ``step`` returns besides its new memory: nothing changed,
#: only the memory changed (the outputs keep their values), or everything.
UNCHANGED, MEMORY, ALL = "unchanged", "memory", "all"


class StateOutputs:
    """The output groups of one system: name -> (DiscreteStateIndex, function
    of the memory vector giving the output)."""

    def __init__(self, system, memory_index, outputs: dict, memory0):
        self.spec = outputs                     # name -> (size, fn)
        self.memory0 = np.array(memory0, dtype=float)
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

    def apply(self, discrete_state, memory, what: str) -> None:
        """Stores the result of a ``step``: ``what`` is UNCHANGED, MEMORY or ALL."""
        if what == ALL:
            self.write(discrete_state, memory)
        elif what == MEMORY:
            self.write_memory(discrete_state, memory)


class PortInputs:
    """A system's inputs in one update, by port name: ``get(name)`` evaluates
    the port on first use and keeps the value, None when it is unconnected.
    A system's ``step`` reads its inputs only through such a reader, so the
    same step runs inside its own LeafSystem (with this one) and inside the
    fused controller (controller.py, which computes the signals itself)."""

    __slots__ = ("_system", "_context", "_values")

    def __init__(self, system, context):
        self._system = system
        self._context = context
        self._values = {}

    def get(self, name):
        if name in self._values:
            return self._values[name]
        port = self._system.GetInputPort(name)
        context = self._context
        value = port.Eval(context) if port.HasValue(context) else None
        self._values[name] = value
        return value
