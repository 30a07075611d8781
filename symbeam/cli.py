"""The ``symbeam`` command line: one module a subcommand in :mod:`symbeam.commands`."""

from __future__ import annotations

import argparse
import importlib
import sys

#: Subcommands, each a module of symbeam.commands with ``add_parser(subparsers)``
#: (which sets ``func`` to the function that runs it).
COMMANDS = ["static", "spinup", "torque", "codegen", "modes", "optimize"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="symbeam", description="Symbolic dynamics of rotating flexible beams (NS-PIM, FEM, AMM).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"symbeam.commands.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"symbeam.commands.{name}":
                raise
            continue
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except ValueError as err:
        print(f"symbeam {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
