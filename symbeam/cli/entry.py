"""The ``symbeam`` command line: one module a subcommand in :mod:`symbeam.cli.commands`.

Every failure ends in one line on stderr, ``symbeam COMMAND: ...`` (what failed, where, what to
try), and an exit status: 0 done, 1 the computation failed, 2 bad input, 130 interrupted
(Ctrl-C, also while the package loads, before any command: ``import symbeam.cli`` loads no
numerical library). ``--debug`` adds the traceback. A reader that closes standard output early
(``symbeam spinup ... | head``) ends the printing, not the run: its files are still written.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
import warnings

#: Subcommands, each a module of symbeam.cli.commands with ``add_parser(subparsers)``
#: (which sets ``func`` to the function that runs it).
COMMANDS = ["static", "spinup", "torque", "codegen", "modes", "linearize", "optimize", "sweep"]
#: Exit statuses.
OK, FAILED, BAD_INPUT, INTERRUPTED = 0, 1, 2, 130


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="symbeam", description="Symbolic dynamics of rotating flexible beams (NS-PIM, FEM, AMM).",
        epilog="Exit status: 0 done, 1 the computation failed, 2 bad input, 130 interrupted.")
    parser.add_argument("--debug", action="store_true", help="show the traceback of a failure")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"symbeam.cli.commands.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"symbeam.cli.commands.{name}":
                raise
            continue
        module.add_parser(sub)
    for p in sub.choices.values():
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="show the traceback of a failure")
    return parser


def failure(err: BaseException) -> tuple[int, str]:
    """Exit status and one-line message of an error ended in a command."""
    from ..errors import SymbeamError
    if isinstance(err, KeyboardInterrupt):
        where = getattr(err, "where", "")
        return INTERRUPTED, f"interrupted{' at ' + where if where else ''} (Ctrl-C)"
    if isinstance(err, ValueError):
        return BAD_INPUT, f"error: {err}"
    if isinstance(err, SymbeamError):
        return FAILED, f"failed: {err}"
    if isinstance(err, MemoryError):
        return FAILED, ("failed: out of memory; try a smaller model (fewer nodes, elements or modes), "
                        "a larger --dt or fewer points")
    if isinstance(err, ArithmeticError):
        return FAILED, (f"failed: {type(err).__name__} ({err}): an input is too large or too small for "
                        "the computation; try values of a physical size")
    if isinstance(err, OSError):
        where = f" ({err.filename})" if getattr(err, "filename", None) else ""
        return FAILED, f"failed: {err.strerror or err}{where}; check the path, the permissions and free space"
    if isinstance(err, RuntimeError):
        last = (str(err).strip().splitlines() or [type(err).__name__])[-1]
        return FAILED, f"failed in CasADi: {last}; try other tolerances, a smaller model or --debug"
    return FAILED, f"failed: internal error {type(err).__name__}: {err}; run with --debug for the traceback"


class _Stdout:
    """Standard output that stops printing, silently, once its reader has closed the pipe."""

    def __init__(self, stream):
        self.stream, self.closed_by_reader = stream, False

    def _guarded(self, name, *args):
        if not self.closed_by_reader:
            try:
                return getattr(self.stream, name)(*args)
            except BrokenPipeError:
                self.closed_by_reader = True
                try:                                    # the interpreter's last flush must not fail
                    os.dup2(os.open(os.devnull, os.O_WRONLY), self.stream.fileno())
                except (OSError, ValueError):
                    pass
        return len(args[0]) if args else None

    def write(self, text):
        return self._guarded("write", text)

    def flush(self):
        self._guarded("flush")

    def __getattr__(self, name):
        return getattr(self.stream, name)


def main(argv: list[str] | None = None) -> int:
    out = sys.stdout if isinstance(sys.stdout, _Stdout) else _Stdout(sys.stdout)
    previous, sys.stdout = sys.stdout, out
    try:
        status = _main(argv)
    except KeyboardInterrupt:           # before a command ran (its own interrupts end in _main)
        print("symbeam: interrupted (Ctrl-C) while starting; nothing was computed", file=sys.stderr)
        status = INTERRUPTED
    finally:
        out.flush()
        sys.stdout = previous
    if status == INTERRUPTED:
        # CPython marks a KeyboardInterrupt that left an exec of a string (a dataclass or a named
        # tuple being made while a module loads) as unhandled, and then ends the process by SIGINT
        # whatever its exit status; the next exec of a string clears the mark
        exec("")
    return status


def _main(argv: list[str] | None) -> int:
    from ..errors import watch_interrupts
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return BAD_INPUT
    def show(message, category, *rest, **kw):
        text = " ".join(str(message).split()).removeprefix("symbeam: ")
        print(f"symbeam {args.command}: warning: {text}", file=sys.stderr)

    try:
        with watch_interrupts(), warnings.catch_warnings():
            warnings.showwarning = show
            return int(args.func(args) or 0)
    except (Exception, KeyboardInterrupt) as err:
        if args.debug:
            traceback.print_exc()
        status, message = failure(err)
        written = getattr(err, "written", None)
        if written:
            message += f" (partial results written to {', '.join(written)})"
        elif status in (FAILED, INTERRUPTED) and getattr(err, "partial", None) is not None:
            message += " (no output file was asked for)"
        elif status == INTERRUPTED:
            message += "; nothing was written"
        print(f"symbeam {args.command}: {' '.join(message.split())}", file=sys.stderr)
        return status
