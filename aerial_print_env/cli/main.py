"""The ``aerial-print`` command: one subcommand per pipeline stage, each in its own module.

Every module of this package that defines ``register(subparsers)`` adds its subcommand; the
subcommand's handler is stored as ``func`` and returns an exit code.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from typing import Sequence

from ..config import ConfigError


def _command_modules() -> list[str]:
    """Names of the subcommand modules of this package (found without importing them)."""
    from . import __path__ as pkg_path

    return sorted(m.name for m in pkgutil.iter_modules(pkg_path) if m.name not in ("main", "common"))


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand, or just ``only`` (faster start-up)."""
    parser = argparse.ArgumentParser(prog="aerial-print", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    names = _command_modules()
    for name in [only] if only in names else names:
        module = importlib.import_module(f"{__package__}.{name}")
        if hasattr(module, "register"):
            module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser(argv[0] if argv else None).parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ConfigError, ValueError, FileNotFoundError) as exc:
        print(f"aerial-print {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"aerial-print {args.command}: interrupted; files written so far are kept", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
