"""The ``symbeam`` command line: the entry point (:mod:`~symbeam.cli.entry`) and one module a
subcommand (:mod:`symbeam.cli.commands`)."""

from .entry import COMMANDS, build_parser, failure, main

__all__ = ["main", "build_parser", "failure", "COMMANDS"]
