"""Where the workbench's files are (importable without cadquad, so the GUI can load
and say what is missing)."""

import os

HERE = os.path.dirname(os.path.abspath(__file__))
ICON = os.path.join(HERE, "Resources", "cadquad.svg")
