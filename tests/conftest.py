import os

# Deprecated Drake APIs fail the tests (../shared/drake/NOTES.md, pitfall 7).
os.environ.setdefault("_DRAKE_DEPRECATION_IS_ERROR", "1")
