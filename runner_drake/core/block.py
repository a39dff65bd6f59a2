"""The interface every controller block has, so that one adapter can run any
block as a Drake LeafSystem (systems.adapter) and one fused system can run
them all (systems.fused).

A block is one of three kinds:

``discrete`` (the filter, the trigger, the step planners, the amplitudes):
    a memory vector (``layout``: its named parts; ``memory0``: its value at
    t = 0), updated every ``period`` seconds by
    ``step(memory, t, inputs) -> (new memory, what)``; ``what`` says which
    outputs may have changed (UNCHANGED, MEMORY: only the memory, ALL). Each
    output is a function of the memory alone, so a shell can keep it in
    state and serve it without running Python.
``continuous`` (the Hopf network): a state vector ``state0`` with
    ``derivatives(state, inputs)``; outputs are functions of (state, inputs).
``stateless`` (the joint map): outputs are functions of the inputs alone.

``inputs`` is a reader: ``inputs.get(name)`` gives the named input as a
float vector (None when the shell has no such signal). A block reads its
inputs only through it and only when it needs them, so a shell evaluates
nothing a tick does not use.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

#: What a discrete ``step`` changed besides the memory: nothing (the memory
#: too is unchanged), only the memory (the outputs keep their values), or
#: everything.
UNCHANGED, MEMORY, ALL = "unchanged", "memory", "all"


@dataclass(frozen=True)
class Output:
    """One output: its size and the function that computes it (of the
    memory, of (state, inputs) or of the inputs, by the block's kind), with
    its unit and meaning in ``doc``."""
    size: int
    fn: Callable
    doc: str = ""


class Block:
    """Base of the controller blocks; see the module docstring.

    Subclasses set ``name``, ``kind``, ``inputs`` (name -> size; the sizes
    are part of the interface) and ``outputs`` (name -> Output), and for the
    discrete kind ``period``, ``layout`` and ``memory0``.
    """

    name: str = ""
    kind: str = "discrete"
    inputs: dict = {}
    outputs: dict = {}
    period: float = 0.0
    layout = None
    memory0: np.ndarray | None = None

    def step(self, memory, t: float, inputs):
        raise NotImplementedError(f"{type(self).__name__} is not a discrete block")

    def derivatives(self, state, inputs):
        raise NotImplementedError(f"{type(self).__name__} is not a continuous block")

    def initial_outputs(self) -> dict:
        """name -> value of each output of a discrete block at t = 0."""
        return {name: np.asarray(out.fn(self.memory0), float).reshape(out.size)
                for name, out in self.outputs.items()}


class Inputs:
    """A plain input reader: ``Inputs(cpg_x=..., reflex_state=...)``, for
    running a block without any shell (tests, notebooks). Unknown names read
    as None."""

    def __init__(self, **values):
        self._values = {k: np.atleast_1d(np.asarray(v, dtype=float))
                        for k, v in values.items()}

    def get(self, name):
        return self._values.get(name)
