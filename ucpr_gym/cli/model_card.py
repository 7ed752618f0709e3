"""Print the metrics table of a model card from an evaluation's episodes.csv.

    python -m ucpr_gym.cli.model_card runs/eval/episodes.csv pretrained:UCPR-v0

The table and its intervals: :func:`ucpr_gym.evaluation.model_card.metrics_table`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from ucpr_gym.evaluation.model_card import metrics_table

__all__ = ["main"]

USAGE = "usage: python -m ucpr_gym.cli.model_card EPISODES_CSV POLICY"


def main(argv: Sequence[str] | None = None) -> None:
    """Print the table for ``argv`` = [EPISODES_CSV, POLICY] (default ``sys.argv[1:]``); any
    other number of arguments exits with the usage line."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) != 2:
        sys.exit(USAGE)
    print(metrics_table(Path(argv[0]), argv[1]), end="")


if __name__ == "__main__":
    main()
