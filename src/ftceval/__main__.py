"""``python -m ftceval``: the same command line as the ``ftceval`` script."""

from ftceval.cli import app

app(prog_name="ftceval")
