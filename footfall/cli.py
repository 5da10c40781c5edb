"""The `footfall` command."""

from __future__ import annotations

import argparse
import sys

from footfall.errors import FootfallError


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (the full usage is in --help)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="footfall", description="Learned bipedal walking on planned footsteps (BRUCE).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    from footfall.commands import bench, check, curves, eval, export, play, report, study, train
    for command in (train, export, check, play, eval, report, study, curves, bench):
        command.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except FootfallError as err:
        print(f"footfall {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # during start-up; long work catches its own and saves first
        print(f"footfall {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
