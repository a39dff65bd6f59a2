"""Experiments built on :func:`runner_drake.simulate.simulate`."""
