"""Arguments shared by commands: parameter file and overrides."""

from __future__ import annotations

import argparse


def add_params_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--params", metavar="FILE", default=None,
                        help="parameter file (TOML, SI); default: the paper's half-car")
    parser.add_argument("--set", metavar="SECTION.KEY=VALUE", action="append", default=[],
                        dest="overrides", help="override a parameter (repeatable), e.g. "
                        "--set pipes.elements_per_pipe=4 or --set 'pipes.diameter=\"8 mm\"'")


def load_params(args):
    from ..params import load
    return load(args.params, args.overrides)
