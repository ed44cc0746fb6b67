"""The base layer: tolerances, optional imports, memory and progress, fork safety.

Nothing here imports any other part of cadquad except :mod:`cadquad.errors`.
"""
