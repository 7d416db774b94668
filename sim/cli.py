"""The ``quadtrack`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from sim import __version__


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="quadtrack",
        description="A simulated quadrotor tracks a moving ground vehicle: MuJoCo world, EKF + polynomial "
        "prediction of the car, linear MPC on OSQP, Rerun recordings and a tracking-error benchmark.",
    )
    parser.add_argument("--version", action="version", version=f"quadtrack {__version__}")
    parser.add_subparsers(dest="command", metavar="COMMAND")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
