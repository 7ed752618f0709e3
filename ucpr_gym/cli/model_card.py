"""Print the metrics table of a model card from an evaluation's episodes.csv, or a shipped
card with the front matter generated from its metrics table and config.

    python -m ucpr_gym.cli.model_card runs/eval/episodes.csv pretrained:UCPR-v0
    python -m ucpr_gym.cli.model_card --front-matter pretrained:UCPR-v0 > MODEL_CARD.md.new

The table and its intervals: :func:`ucpr_gym.evaluation.model_card.metrics_table`; the front
matter: :mod:`ucpr_gym.evaluation.card_front_matter`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from ucpr_gym.evaluation.model_card import metrics_table
from ucpr_gym.evaluation.pretrained import PREFIX, card_with_front_matter

__all__ = ["main"]

USAGE = (
    "usage: python -m ucpr_gym.cli.model_card EPISODES_CSV POLICY\n"
    "       python -m ucpr_gym.cli.model_card --front-matter pretrained:NAME"
)


def main(argv: Sequence[str] | None = None) -> None:
    """Print the table for ``argv`` = [EPISODES_CSV, POLICY] (default ``sys.argv[1:]``); any
    other number of arguments exits with the usage line."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) != 2:
        sys.exit(USAGE)
    if argv[0] == "--front-matter":
        print(card_with_front_matter(argv[1].removeprefix(PREFIX)), end="")
        return
    print(metrics_table(Path(argv[0]), argv[1]), end="")


if __name__ == "__main__":
    main()
