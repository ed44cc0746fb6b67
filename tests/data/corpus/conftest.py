# The part scripts build CAD models when imported: pytest's doctest collection
# (--doctest-modules) must not import them; tests/test_corpus.py reads their STEP files.
collect_ignore_glob = ["*.py"]
