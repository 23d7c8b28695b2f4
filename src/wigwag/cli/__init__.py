"""The ``wigwag`` command: one module per command group, each command a thin layer over a
library function (parse the options, call it, print what it returns, exit with a code).

- :mod:`~wigwag.cli.program`: the Typer app, ``--version``/``--verbose``, the exit codes
  (:func:`~wigwag.cli.program.command`) and :func:`main`;
- :mod:`~wigwag.cli.run`: ``run``, ``replay``, ``demo``, ``explore``;
- :mod:`~wigwag.cli.configs`: ``check``, ``list``, ``show``;
- :mod:`~wigwag.cli.record`, :mod:`~wigwag.cli.train`, :mod:`~wigwag.cli.evaluate`
  (``eval``, ``spot``): learning;
- :mod:`~wigwag.cli.macro`, :mod:`~wigwag.cli.nodes` (``node``, ``launch``),
  :mod:`~wigwag.cli.negatives`, :mod:`~wigwag.cli.bag`: the command groups;
- :mod:`~wigwag.cli.flags` (the spec's flags), :mod:`~wigwag.cli.options` (the options
  commands share), :mod:`~wigwag.cli.progress`, :mod:`~wigwag.cli.stderr`.
"""

# isort: off
# Importing a module registers its commands, in this order in `wigwag --help`.
from wigwag.cli import run, configs, record, train, evaluate, macro, nodes, negatives, bag
from wigwag.cli.program import app, main

# isort: on

__all__ = [
    "app", "bag", "configs", "evaluate", "macro", "main", "negatives", "nodes", "record", "run", "train",
]  # fmt: skip
