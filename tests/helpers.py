"""Helpers shared by the unit tests."""

import numpy as np


def step_discrete(system, context, t, **inputs):
    """Fixes the inputs, runs the system's periodic discrete update at time t
    and stores the new discrete state in ``context``."""
    context.SetTime(t)
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(context, np.atleast_1d(np.asarray(value, float)))
    new = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(new)
    return context
