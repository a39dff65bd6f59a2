"""The live page's controls: the Meshcat server (``open_meshcat``) and the
buttons and sliders in its control panel (:class:`Controls`)."""

from __future__ import annotations

import logging

import numpy as np

from ..config import ConfigError

#: The sliders' ranges: force (N) and duration (s).
FORCE_RANGE = (0.0, 600.0, 10.0)
DURATION_RANGE = (0.05, 1.0, 0.05)

PUSH_LEFT, PUSH_RIGHT = "Push left", "Push right"
REFLEX = "Reflex on/off"
RESET, STOP = "Reset", "Stop"
FORCE, DURATION = "Push force (N)", "Push duration (s)"
STRATEGY_PREFIX = "Strategy: "


def check_port(port: int | None) -> None:
    """A port Meshcat can listen on: None (Meshcat picks one from 7000) or
    1024..65535."""
    if port is not None and not 1024 <= port <= 65535:
        raise ConfigError(f"--port {port}: choose a port in 1024..65535")


def open_meshcat(port: int | None):
    """A Meshcat server on localhost (``port`` or the first free one from
    7000); a port in use is a ConfigError naming it."""
    from pydrake.geometry import Meshcat, MeshcatParams
    check_port(port)
    params = MeshcatParams()
    if port is not None:
        params.port = port
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.WARNING)      # live prints its own URL line
    try:
        return Meshcat(params)
    except RuntimeError as e:
        raise ConfigError(f"--port {port}: Meshcat could not listen there (in use?): "
                          f"{str(e).splitlines()[0]}")
    finally:
        drake_log.setLevel(level)


class Controls:
    """The live buttons and sliders in Meshcat's control panel; ``poll``
    returns the buttons clicked since the last poll."""

    def __init__(self, meshcat, force: float, duration: float, strategies):
        self.meshcat = meshcat
        self.strategies = list(strategies)
        self.buttons = [(PUSH_LEFT, "ArrowLeft"), (PUSH_RIGHT, "ArrowRight"),
                        (REFLEX, ""), *[(STRATEGY_PREFIX + s, "") for s in self.strategies],
                        (RESET, ""), (STOP, "")]
        for name, key in self.buttons:
            meshcat.AddButton(name, key)
        meshcat.AddSlider(FORCE, *FORCE_RANGE[:2], FORCE_RANGE[2],
                          float(np.clip(force, *FORCE_RANGE[:2])))
        meshcat.AddSlider(DURATION, *DURATION_RANGE[:2], DURATION_RANGE[2],
                          float(np.clip(duration, *DURATION_RANGE[:2])))
        self._seen = {name: 0 for name, _ in self.buttons}

    def poll(self) -> list[str]:
        clicked = []
        for name, _ in self.buttons:
            n = self.meshcat.GetButtonClicks(name)
            if n > self._seen[name]:
                clicked.append(name)
            self._seen[name] = n
        return clicked

    def force(self) -> float:
        return float(self.meshcat.GetSliderValue(FORCE))

    def duration(self) -> float:
        return float(self.meshcat.GetSliderValue(DURATION))

    def delete(self) -> None:
        self.meshcat.DeleteAddedControls()
