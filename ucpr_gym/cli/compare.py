"""``ucpr compare EPISODES_CSV --reference NAME [--metric COLUMN]``: paired differences of one
metric between the policies of one evaluation (:mod:`ucpr_gym.evaluation.paired`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ucpr_gym.evaluation.paired import paired_table

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "compare",
        help="paired differences of a metric between the policies of one evaluation",
        description="Per run folder of every policy in an evaluation's episodes.csv (written "
        "by `ucpr evaluate`): the mean over the shared evaluation episodes of (run − "
        "reference) in one metric, with its 95 % bootstrap interval over episodes, and for a "
        "policy with several runs the IQM across them with its 95 % stratified-bootstrap "
        "interval across runs. Prints a markdown table.",
    )
    p.add_argument("episodes", type=Path, help="an evaluation's episodes.csv")
    p.add_argument(
        "--reference",
        required=True,
        help="the policy to subtract, one with a single run (e.g. a scripted baseline: "
        "calibrating_cascade, mast_route)",
    )
    p.add_argument(
        "--metric",
        default="rms_error_m",
        help="an episodes.csv column (e.g. success, tension_ripple_n_s, episode_return; "
        "lengths shown in mm)",
    )


def run(args: argparse.Namespace) -> int:
    print(paired_table(args.episodes, args.reference, args.metric), end="")
    return 0
