"""``aerial-print evaluate``: the classical controllers (and trained policies) over scenarios and seeds.

Writes results.json, results.csv and results.md into ``--out``, updated after every episode, so
Ctrl-C keeps what was finished.
"""

from __future__ import annotations

import argparse

from ..evaluation.cli_args import add_arguments, run_from_args


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``evaluate`` subcommand."""
    p = subparsers.add_parser("evaluate", help="evaluate SE(3), SE(3)+integral and residual policies",
                              description=__doc__.splitlines()[0])
    add_arguments(p)
    p.set_defaults(func=handler)


def handler(args: argparse.Namespace) -> int:
    return run_from_args(args)
