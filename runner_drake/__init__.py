"""runner-drake: the CPG lateral-impact controller of Luo et al. for the
quadruped Runner, as one Drake block diagram (see README.md).

Entry points: :func:`runner_drake.systems.diagram.build_diagram`,
:func:`runner_drake.simulate.simulate`, the ``runner-drake`` command
(:mod:`runner_drake.cli`) and the typed config in :mod:`runner_drake.config`.

This module stays import-light (only :mod:`os`): importing ``runner_drake``
does not import Drake or numba, so a notebook's first cell can use
:func:`running_as_test` before anything heavy is loaded.
"""

import os

__version__ = "0.1.0"

#: The environment variable that tests/test_notebooks.py sets to ``"1"`` in
#: the kernel that executes each notebook.
TEST_ENVIRONMENT_VARIABLE = "RUNNER_DRAKE_QUICK"


def running_as_test() -> bool:
    """True when the test suite is executing the code (a notebook, mostly).

    tests/test_notebooks.py runs every notebook with the environment variable
    ``RUNNER_DRAKE_QUICK=1`` (:data:`TEST_ENVIRONMENT_VARIABLE`); a notebook
    then chooses short simulations (``quick = running_as_test()``). Unset, or
    any other value, means a person is running it: the full-length runs. It
    is the flag of RussTedrake/underactuated's ``running_as_notebook`` the
    other way round. The variable is read at each call, not at import.
    """
    return os.environ.get(TEST_ENVIRONMENT_VARIABLE) == "1"
