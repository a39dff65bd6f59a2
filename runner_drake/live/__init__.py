"""``runner-drake live``: the trotting robot in the browser, paced to real
time, pushed from Meshcat's control panel.

The simulation advances in short chunks (:data:`CHUNK` of simulated time,
one Meshcat frame each) with ``Simulator.AdvanceTo``; between chunks the
loop reads the controls, arms or ends a push, moves the camera, the CoM
ball, the push arrow and the status label, and sleeps until the wall clock
catches up with the simulated time. A push is armed at run time by setting
the LateralPush system's state (``LateralPush.apply``) at a chunk boundary
and cleared at the boundary that ends it, so the plant's steps from the
push's start to its end feel it and no Python runs per plant step.

Each push gets the project's verdict (metrics.recovery_verdict_at on the logs
from the push on): recovered once the push and the reflex are over and the
last ``simulation.recovery_window`` seconds are in the trot's attitude band
with a calm filtered acceleration; fell when the fall monitor says so.
Turning the reflex on or off and choosing a strategy build the matching
diagram (kept for later switches) and restart the robot from its start
pose, as Reset does.

Everything that happens is printed as one line (``live: ...``) on stdout:
the URL, the pushes, the reflex firing and releasing, the verdicts, resets,
and on exit the real-time factors (:class:`RealTimeMeter`).

The package by job: :mod:`.session` (the loop), :mod:`.controls` (Meshcat
and its control panel), :mod:`.verdicts` (a push's verdict, the reflex's
state), :mod:`.meter` (the real-time meter).
"""

from .controls import (FORCE_RANGE, DURATION_RANGE, PUSH_LEFT, PUSH_RIGHT, REFLEX, RESET,
                       STOP, FORCE, DURATION, STRATEGY_PREFIX, check_port, open_meshcat,
                       Controls)
from .meter import (MAX_LAG, Window, PushRecord, RealTimeMeter)
from .verdicts import (VERDICT_WAIT, JUDGE_PERIOD, felt_steps, push_verdict, reflex_state)
from .session import (CHUNK, STATES, LiveSession, run_live)

__all__ = ['FORCE_RANGE', 'DURATION_RANGE', 'PUSH_LEFT', 'PUSH_RIGHT', 'REFLEX',
           'RESET', 'STOP', 'FORCE', 'DURATION', 'STRATEGY_PREFIX', 'check_port',
           'open_meshcat', 'Controls', 'MAX_LAG', 'Window', 'PushRecord',
           'RealTimeMeter', 'VERDICT_WAIT', 'JUDGE_PERIOD', 'felt_steps',
           'push_verdict', 'reflex_state', 'CHUNK', 'STATES', 'LiveSession', 'run_live']
