"""The ``mfmlab`` command line: ``mfmlab simulate | decay | stats | rao | log | rig | assign | grade``.

Each area of the package owns its sub-commands in its own module, which exposes
``register(subparsers)``; this file only collects them. A module listed here that does not
exist yet is skipped, but an existing module that fails to import raises (never hidden).
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
from collections.abc import Sequence

#: Modules that contribute sub-commands, in the order they appear in ``mfmlab --help``.
COMMAND_MODULES: tuple[str, ...] = (
    "mfmlab.commands.simulate",   # mfmlab simulate
    "mfmlab.commands.tank",       # mfmlab decay | stats | rao
    "mfmlab.logbook.cli",         # mfmlab log ...
    "mfmlab.rig.cli",             # mfmlab rig ...
    "mfmlab.grading.cli",         # mfmlab assign | grade
)


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser, with every available sub-command registered."""
    parser = argparse.ArgumentParser(prog="mfmlab", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        if importlib.util.find_spec(name.rsplit(".", 1)[0]) is None:
            continue
        if importlib.util.find_spec(name) is None:
            continue
        importlib.import_module(name).register(sub)
    return parser


def _version() -> str:
    from mfmlab import __version__

    return f"mfmlab {__version__}"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mfmlab`` console script; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("mfmlab: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
