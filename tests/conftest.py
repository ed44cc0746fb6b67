import os

from hypothesis import settings

settings.register_profile("cadquad", max_examples=100, deadline=None)
# HYPOTHESIS_PROFILE=thorough runs many more random domains (not in CI).
settings.register_profile("thorough", max_examples=3000, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "cadquad"))

# tests/freecad holds scripts that FreeCAD runs (tests/test_freecad.py drives them):
# they import FreeCAD, so pytest's doctest collection must not import them.
collect_ignore = ["freecad"]
