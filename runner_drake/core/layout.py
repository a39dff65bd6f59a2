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
        #: name -> slice (a plain dict, for code that reads parts by name
        #: at every tick).
        self.slices: dict[str, slice] = {}
        start = 0
        for name, size in sizes.items():
            if int(size) < 1:
                raise ValueError(f"layout part {name!r} must have a size >= 1, got {size}")
            self.slices[name] = slice(start, start + int(size))
            start += int(size)
        self.size = start
        self.names = tuple(self.slices)
        # Each part is also a plain attribute (read in every tick, so no
        # __getattr__ call); a name that would hide the class's own is refused.
        for name, part in self.slices.items():
            if name.isidentifier():
                if hasattr(type(self), name) or name in self.__dict__:
                    raise ValueError(f"layout part name {name!r} is reserved")
                setattr(self, name, part)

    def __getitem__(self, name: str) -> slice:
        return self.slices[name]

    def __contains__(self, name: str) -> bool:
        return name in self.slices

    def items(self):
        return self.slices.items()

    def width(self, name: str) -> int:
        s = self.slices[name]
        return s.stop - s.start

    def index(self, name: str) -> int:
        """The position of a one-element part."""
        if self.width(name) != 1:
            raise ValueError(f"layout part {name!r} has {self.width(name)} elements")
        return self.slices[name].start

    def pack(self, **values) -> np.ndarray:
        out = np.zeros(self.size)
        for name, value in values.items():
            out[self.slices[name]] = value
        return out

    def __repr__(self) -> str:
        parts = ", ".join(f"{k}={self.width(k)}" for k in self.slices)
        return f"Layout({parts})"
