"""Named layouts of state vectors: a block's memory is one float vector, and
its parts are read and written by name, never by a bare index."""

from __future__ import annotations

import numpy as np


class Layout:
    """Named, contiguous parts of a vector, in order.

    ``Layout(active=1, direction=1, hip_y=4)`` gives ``layout.size == 6``,
    ``layout.active == slice(0, 1)``, ``layout.index("direction") == 1``
    (for one-element parts) and ``layout.names``. ``layout.pack(active=1.0,
    hip_y=[...])`` builds a vector (unnamed parts are 0).
    """

    def __init__(self, **sizes: int):
        self._slices: dict[str, slice] = {}
        start = 0
        for name, size in sizes.items():
            if int(size) < 1:
                raise ValueError(f"layout part {name!r} must have a size >= 1, got {size}")
            self._slices[name] = slice(start, start + int(size))
            start += int(size)
        self.size = start

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._slices)

    def __getattr__(self, name: str) -> slice:
        try:
            return self.__dict__["_slices"][name]
        except KeyError:
            raise AttributeError(f"layout has no part {name!r}") from None

    def __getitem__(self, name: str) -> slice:
        return self._slices[name]

    def __contains__(self, name: str) -> bool:
        return name in self._slices

    def items(self):
        return self._slices.items()

    def width(self, name: str) -> int:
        s = self._slices[name]
        return s.stop - s.start

    def index(self, name: str) -> int:
        """The position of a one-element part."""
        if self.width(name) != 1:
            raise ValueError(f"layout part {name!r} has {self.width(name)} elements")
        return self._slices[name].start

    def pack(self, **values) -> np.ndarray:
        out = np.zeros(self.size)
        for name, value in values.items():
            out[self._slices[name]] = value
        return out

    def __repr__(self) -> str:
        parts = ", ".join(f"{k}={self.width(k)}" for k in self._slices)
        return f"Layout({parts})"
