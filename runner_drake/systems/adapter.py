"""BlockSystem: any core block (runner_drake.core.block) as a Drake LeafSystem.

One adapter serves every block, by its kind:

* discrete: the memory is one discrete-state group, each output a group of
  its own that the periodic update refreshes when ``step`` says ALL, served
  by ``DeclareStateOutputPort``: reading an output runs no Python;
* continuous: the block's state is the system's continuous state; the
  output named by the block's ``state_output`` is served from it, the others
  are computed from (state, inputs);
* stateless: each output is computed from the inputs (direct feedthrough).

Every input port has the block's name and size. A block reads its inputs
through :class:`PortInputs`, which evaluates a port only when read and
gives None for an unconnected one.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, ContinuousStateIndex, LeafSystem

from ..core.block import ALL, MEMORY


class PortInputs:
    """A system's inputs in one evaluation, by port name: ``get(name)``
    evaluates the port on first use and keeps the value, None when it is
    unconnected."""

    __slots__ = ("_system", "_context", "_values")

    def __init__(self, system, context):
        self._system = system
        self._context = context
        self._values = {}

    def get(self, name):
        if name in self._values:
            return self._values[name]
        port = self._system.input_ports.get(name) or self._system.GetInputPort(name)
        context = self._context
        value = port.Eval(context) if port.HasValue(context) else None
        self._values[name] = value
        return value


class BlockSystem(LeafSystem):
    """A core block as a LeafSystem named after it (see the module docstring).

    Ports: the block's ``inputs`` and ``outputs``, by name and size; units
    and equations are in the block's docstring.
    """

    def __init__(self, block):
        super().__init__()
        self.block = block
        self.set_name(block.name)
        #: The input ports by name (PortInputs reads them every evaluation).
        self.input_ports = {name: self.DeclareVectorInputPort(name, size)
                            for name, size in block.inputs.items()}
        if block.kind == "discrete":
            self._declare_discrete(block)
        elif block.kind == "continuous":
            self._declare_continuous(block)
        elif block.kind == "stateless":
            for name, out in block.outputs.items():
                self.DeclareVectorOutputPort(name, out.size, self._calc(out.fn))
        else:
            raise ValueError(f"block {block.name!r} has an unknown kind {block.kind!r}")

    # --- discrete ---------------------------------------------------------
    def _declare_discrete(self, block):
        self.memory_index = self.DeclareDiscreteState(BasicVector(block.memory0))
        self.output_groups = []
        for name, value in block.initial_outputs().items():
            index = self.DeclareDiscreteState(BasicVector(value))
            self.DeclareStateOutputPort(name, index)
            self.output_groups.append((index, block.outputs[name].fn))
        self.DeclarePeriodicDiscreteUpdateEvent(block.period, 0.0, self._update)

    def _update(self, context, discrete_state):
        memory, what = self.block.step(
            context.get_discrete_state(self.memory_index).get_value(),
            context.get_time(), PortInputs(self, context))
        if what in (MEMORY, ALL):
            discrete_state.get_mutable_vector(self.memory_index).SetFromVector(memory)
        if what == ALL:
            for index, fn in self.output_groups:
                discrete_state.get_mutable_vector(index).SetFromVector(
                    np.atleast_1d(fn(memory)))

    # --- continuous -------------------------------------------------------
    def _declare_continuous(self, block):
        self.DeclareContinuousState(BasicVector(block.state0))
        for name, out in block.outputs.items():
            if name == getattr(block, "state_output", None):
                self.DeclareStateOutputPort(name, ContinuousStateIndex(0))
            else:
                self.DeclareVectorOutputPort(
                    name, out.size, self._calc_of_state(out.fn),
                    prerequisites_of_calc={self.xc_ticket(),
                                           self.all_input_ports_ticket()})

    def DoCalcTimeDerivatives(self, context, derivatives):
        if self.block.kind != "continuous":
            return                       # Drake asks every leaf of the diagram
        state = context.get_continuous_state_vector().CopyToVector()
        derivatives.get_mutable_vector().SetFromVector(
            self.block.derivatives(state, PortInputs(self, context)))

    def _calc_of_state(self, fn):
        def calc(context, output):
            state = context.get_continuous_state_vector().CopyToVector()
            output.SetFromVector(fn(state, PortInputs(self, context)))
        return calc

    # --- stateless ----------------------------------------------------------
    def _calc(self, fn):
        def calc(context, output):
            output.SetFromVector(fn(PortInputs(self, context)))
        return calc
