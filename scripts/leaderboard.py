"""Render the leaderboard page, docs/results/leaderboard.md, from its data files.

    python scripts/leaderboard.py [--folder docs/results] [--check]

The data are the ``leaderboard_<env id>.csv`` files that ``ucpr evaluate … --leaderboard``
writes (:mod:`ucpr_gym.evaluation.leaderboard`); the page is
:func:`ucpr_gym.evaluation.leaderboard_page.render` of them. ``--check`` writes nothing and
exits 1 (with one line naming this command) when the page differs from what its data render.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ucpr_gym.durable import replace_file
from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.leaderboard_page import PAGE, load_boards, render, stale

FOLDER = Path(__file__).resolve().parents[1] / "docs" / "results"


def main(argv: list[str] | None = None) -> int:
    """Write (or ``--check``) the page; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--folder", type=Path, default=FOLDER, help="folder of the CSV files and the page"
    )
    parser.add_argument(
        "--check", action="store_true", help="exit 1 if the page is out of date; write nothing"
    )
    args = parser.parse_args(argv)
    try:
        if args.check:
            reason = stale(args.folder)
            if reason:
                print(reason, file=sys.stderr)
                return 1
            return 0
        page = replace_file(args.folder / PAGE, render(load_boards(args.folder)))
    except CliError as err:
        print(f"leaderboard: error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
