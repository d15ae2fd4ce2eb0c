"""The command lines (``python scripts/NAME.py --help``), importable as ``tsfuzzy.scripts.NAME`` so
that the tests call a script's ``main(argv)`` in their own process by importing it (never by
loading its file).  The reproductions of the seeds live in :mod:`tsfuzzy.reproduction`; their
scripts here are front-ends over it."""
