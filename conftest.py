"""pytest's doctest collection imports every module under cadquad/; the compiled sweep's
imports numba, an extra (cadquad[fast]): without it, that module is not collected (its
tests in tests/test_kernels_compiled.py say they are skipped, and why)."""

import importlib.util

collect_ignore = [] if importlib.util.find_spec("numba") else ["cadquad/kernels/_sweep_nb.py"]
