"""Helpers shared by the unit tests."""

import numpy as np

from runner_drake.core.block import ALL, UNCHANGED, Inputs


class Stepper:
    """Runs a discrete core block without any shell: ``step(t, **inputs)``
    applies one update as a shell does (the memory unless UNCHANGED, the
    outputs only when ALL), ``output(name)`` reads an output after it."""

    def __init__(self, block):
        self.block = block
        self.memory = np.array(block.memory0, dtype=float)
        self.outputs = block.initial_outputs()

    def step(self, t, **inputs):
        memory, what = self.block.step(self.memory.copy(), t, Inputs(**inputs))
        if what != UNCHANGED:
            self.memory = np.array(memory, dtype=float)
        if what == ALL:
            self.outputs = {name: np.atleast_1d(np.asarray(out.fn(self.memory), float))
                            for name, out in self.block.outputs.items()}
        return self

    def output(self, name):
        return self.outputs[name]


def step_discrete(system, context, t, **inputs):
    """Fixes the inputs of a Drake system, runs its periodic discrete update
    at time t and stores the new discrete state in ``context``."""
    context.SetTime(t)
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(context, np.atleast_1d(np.asarray(value, float)))
    new = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(new)
    return context
