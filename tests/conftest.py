import os

# Deprecated Drake APIs fail the tests.
os.environ.setdefault("_DRAKE_DEPRECATION_IS_ERROR", "1")
