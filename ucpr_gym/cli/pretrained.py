"""``ucpr pretrained [--card NAME]``: list the shipped pretrained agents or print a model card."""

from __future__ import annotations

import argparse

from ucpr_gym.evaluation.pretrained import PREFIX, model_card, pretrained_listing

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "pretrained",
        help="list the shipped pretrained agents (or print one's model card)",
        description="List the pretrained agents shipped with the package (one line each: "
        f"{PREFIX}<name> and its model card's headline), or print the model card of one. "
        f"Evaluate one with `ucpr evaluate --env ENV --model {PREFIX}<name>`.",
    )
    p.add_argument(
        "--card",
        dest="name",
        metavar="NAME",
        default=None,
        help=f"print this agent's MODEL_CARD.md (NAME with or without '{PREFIX}'; default: "
        "list them all)",
    )


def run(args: argparse.Namespace) -> int:
    if args.name is None:
        print(pretrained_listing())
    else:
        name = args.name[len(PREFIX) :] if args.name.startswith(PREFIX) else args.name
        print(model_card(name), end="")
    return 0
