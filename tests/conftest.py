import os

# Deprecated Drake APIs fail the tests.
os.environ.setdefault("_DRAKE_DEPRECATION_IS_ERROR", "1")

# The suite tests the compiled kernels: a kernel missing from the cache
# compiles in the process that calls it (core/compiled.py's jit_mode
# ``wait``); the tests of the other modes set them themselves.
os.environ.setdefault("RUNNER_DRAKE_JIT", "wait")
