"""The `footfall` command."""

from __future__ import annotations

import argparse
import errno
import sys

from footfall.errors import FootfallError
from footfall.machine import available_memory_bytes


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (the full usage is in --help)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="footfall", description="Learned bipedal walking on planned footsteps (BRUCE).")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    from footfall.commands import bench, check, curves, eval, export, play, report, robot, study, train, view
    for command in (train, export, check, play, view, eval, report, study, curves, bench, robot):
        command.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    prog = "footfall"
    try:
        args = build_parser().parse_args(argv)  # imports torch and every command: seconds of start-up
        prog = f"footfall {args.command}"
        return args.func(args)
    except FootfallError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return err.exit_status
    except KeyboardInterrupt:  # during start-up; long work catches its own and saves first
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except OSError as err:
        if err.errno not in (errno.ENOSPC, errno.EDQUOT):
            raise
        # a write that does not go through footfall.io (TensorBoard's, a library's)
        print(f"{prog}: error: no space left on the disk{f' for {err.filename}' if err.filename else ''}",
              file=sys.stderr)
        return 1
    except (MemoryError, RuntimeError) as err:
        # MemoryError is also C++'s std::bad_alloc (pybind11); torch's allocators raise RuntimeError
        if isinstance(err, RuntimeError) and not any(s in str(err) for s in _OUT_OF_MEMORY):
            raise
        print(f"{prog}: error: out of memory ({type(err).__name__}), {available_memory_bytes() / 2**30:.1f} GiB "
              f"available now: ask for less (--num-envs, trials, workers)", file=sys.stderr)
        return 1


# what torch and C++ say when an allocation fails
_OUT_OF_MEMORY = ("bad_alloc", "can't allocate memory", "not enough memory", "out of memory")


if __name__ == "__main__":
    sys.exit(main())
