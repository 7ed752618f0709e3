"""``ucpr evaluate --model`` values: each occurrence is one policy with one or more run folders
(one per training seed), optionally labelled ``LABEL=RUN``; checked before anything runs."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ucpr_gym.cli.command import CliError
from ucpr_gym.training.model_policy import _run_files

__all__ = ["ModelSpec", "ModelRuns", "parse_model_args", "read_model_runs"]


@dataclass(frozen=True)
class ModelSpec:
    """One ``--model`` occurrence: an optional label and its run folders (or model.zip files,
    or ``pretrained:<name>``)."""

    label: str | None
    runs: tuple[str, ...]


@dataclass(frozen=True)
class ModelRuns:
    """A :class:`ModelSpec` with every run's ``config.yml`` read."""

    spec: ModelSpec
    configs: tuple[dict[str, Any], ...]

    @property
    def training_seeds(self) -> tuple[int | None, ...]:
        return tuple(
            c.get("seed") if isinstance(c.get("seed"), int) else None for c in self.configs
        )


def _split_label(item: str) -> tuple[str | None, str]:
    """``LABEL=RUN`` → (LABEL, RUN); a value with no ``=``, with a path separator before it, or
    naming an existing file or folder is a run as it stands."""
    head, sep, tail = item.partition("=")
    if not sep or "/" in head or os.sep in head or Path(item).exists():
        return None, item
    return head, tail


def parse_model_args(occurrences: Sequence[Sequence[str]]) -> list[ModelSpec]:
    """One :class:`ModelSpec` per ``--model`` occurrence (``nargs="+"``, ``action="append"``).

    The first value may carry the label: ``--model PPO=runs/ppo/UCPR-v0_1 runs/ppo/UCPR-v0_2``.
    """
    specs = []
    for values in occurrences:
        label, first = _split_label(values[0])
        if label is not None and not label.strip():
            raise CliError(f"--model {values[0]}: empty label before '='")
        if not first:
            raise CliError(f"--model {values[0]}: no run folder after the label")
        for later in values[1:]:
            if _split_label(later)[0] is not None and not Path(_split_label(later)[1]).exists():
                raise CliError(
                    f"--model {later}: a label goes on the first run folder of its --model "
                    f"(--model LABEL=RUN1 RUN2 ...)"
                )
        runs = (first, *values[1:])
        if len(set(runs)) != len(runs):
            dup = next(r for r in runs if runs.count(r) > 1)
            raise CliError(f"--model: {dup} is given twice for one policy (one run per seed)")
        specs.append(ModelSpec(None if label is None else label.strip(), runs))
    return specs


def read_model_runs(specs: Sequence[ModelSpec]) -> list[ModelRuns]:
    """Read every run's ``config.yml``; a value that is not a run, or one policy whose runs
    were trained on different env ids or algorithms, is a CliError."""
    out = []
    for spec in specs:
        configs = tuple(_run_files(run)[2] for run in spec.runs)
        for key, what in (("env", "env ids"), ("algo", "algorithms")):
            seen = {str(c.get(key)) for c in configs if c.get(key) is not None}
            if len(seen) > 1:
                raise CliError(
                    f"--model {' '.join(spec.runs)}: one policy's runs have different {what} "
                    f"({', '.join(sorted(seen))}); give each its own --model"
                )
        out.append(ModelRuns(spec, configs))
    return out
