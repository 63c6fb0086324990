"""The ``buffet`` command line. Each sub-command lives in its own module exposing ``register(subparsers)``."""
import argparse
import importlib
import sys
import warnings

from buffet.runs.executors import summarise_warnings

# Modules that contribute sub-commands; each defines register(subparsers) -> None.
COMMAND_MODULES = ("cases", "fd", "td", "run", "sweep", "study")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="buffet",
        description="Wind buffeting and flutter of long-span bridges: frequency-domain and time-domain solvers "
        "on one set of definitions, compared with each other and with published benchmarks. SI units throughout.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(f"buffet.cli.{name}").register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    # A sweep over frequencies or speeds can raise the same warning hundreds of times (a derivative table held
    # beyond its range at every low frequency): each kind is reported once, with a count, when the command ends.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            status = int(args.handler(args) or 0)
        except (ValueError, FileNotFoundError, RuntimeError) as error:
            print(f"buffet {args.command}: error: {error}", file=sys.stderr)
            status = 1
    summarise_warnings([(item.category.__name__, str(item.message)) for item in caught])
    return status


if __name__ == "__main__":
    sys.exit(main())
