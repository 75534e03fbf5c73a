"""``refuel train sac|ddpg --seed S --episodes N --out DIR [...]``: rendezvous training.

A thin front to ``python -m refuel_sac_training.train`` (Stable-Baselines3 SAC or DDPG on the
rendezvous environment, progress bar, checkpoints, ``--resume``, learning curves as CSV and PNG);
every option after the algorithm is passed through (``refuel train sac --help`` lists them).
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("rest", nargs=argparse.REMAINDER, help="sac|ddpg and the training options")


def run(args: argparse.Namespace) -> int:
    from refuel_sac_training.train import main

    return main(list(args.rest))
