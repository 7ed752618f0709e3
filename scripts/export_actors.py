"""Write the actor files (``actor.json`` + ``actor.npz``) of the shipped pretrained agents, or
of any run folder, from their ``model.zip`` — the files ``ucpr evaluate`` runs without SB3 and
without unpickling anything.

Usage::

    python scripts/export_actors.py                      # every shipped agent
    python scripts/export_actors.py UCPR-v0 UCPR-v0-demo # these shipped agents
    python scripts/export_actors.py --run runs/ppo/UCPR-v0_3

Rerunning it on an unchanged ``model.zip`` rewrites the same arrays. The format is in
:mod:`ucpr_gym.training.sb3.numpy_actor` (PPO's MLP actors, and SAC's and TQC's with
``squash: tanh``); a policy the numpy actor cannot compute (a CNN, gSDE, a non-Gaussian head,
TD3, CrossQ) is refused in one line and keeps its model.zip. An SBX run (``framework: sbx``
in its ``config.yml``; ``ucpr train`` already wrote its actor file) is loaded by SBX, which
unpickles: only with ``UCPR_TRUST_MODEL_PICKLES=1`` set."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ucpr_gym.errors import CliError
from ucpr_gym.evaluation import pretrained as pt
from ucpr_gym.training.sb3.factory import ALGOS, algo_class, framework_of
from ucpr_gym.training.sb3.model_zip import export_actor


def export(folder: Path) -> str:
    """Export one run folder; returns the line printed for it."""
    cfg = pt.read_run_config(folder / "config.yml")
    algo = cfg.get("algo", "ppo")
    if algo not in ALGOS:
        raise CliError(f"{folder / 'config.yml'}: algo {algo!r} not in {ALGOS}")
    framework = framework_of(cfg, str(folder / "config.yml"))
    exported = export_actor(folder, algo_class(algo, framework), framework)
    widths = [w.shape[0] for w in exported.actor.weights]
    return f"{folder}: {exported.actor.activation} MLP {widths}, actor.json + actor.npz written"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="shipped agents (default: all)")
    parser.add_argument("--run", type=Path, action="append", default=[], help="a run folder")
    args = parser.parse_args(argv)
    try:
        names = args.names or ([] if args.run else pt.list_pretrained())
        folders = [pt.pretrained_dir(n) for n in names] + list(args.run)
        for folder in folders:
            print(export(folder))
    except CliError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
