"""The version of cadquad (``cadquad.__version__``), where the command line can read it."""

__version__ = "0.1.0"
