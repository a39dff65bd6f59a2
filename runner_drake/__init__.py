"""runner-drake: the CPG lateral-impact controller of Luo et al. for the
quadruped Runner, as one Drake block diagram (see README.md).

Entry points: :func:`runner_drake.diagram.build_diagram`,
:func:`runner_drake.simulate.simulate`, the ``runner-drake`` command
(:mod:`runner_drake.cli`) and the typed config in :mod:`runner_drake.config`.
"""

__version__ = "0.1.0"
