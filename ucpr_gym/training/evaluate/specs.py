"""``ucpr evaluate --model`` values: each occurrence is one policy with one or more run folders
(one per training seed), optionally labelled ``LABEL=RUN``; checked before anything runs,
loaded, and their results grouped back into one :class:`PolicyRuns` per policy."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.loop import EvaluationResult
from ucpr_gym.evaluation.pretrained import run_files
from ucpr_gym.evaluation.reporting import PolicyRuns
from ucpr_gym.training.sb3.model_policy import SB3Policy, load_model_policy

__all__ = [
    "ModelRuns",
    "ModelSpec",
    "group_results",
    "load_policies",
    "parse_model_args",
    "read_model_runs",
]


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
        configs = tuple(run_files(run)[2] for run in spec.runs)
        for key, what in (("env", "env ids"), ("algo", "algorithms")):
            seen = {str(c.get(key)) for c in configs if c.get(key) is not None}
            if len(seen) > 1:
                raise CliError(
                    f"--model {' '.join(spec.runs)}: one policy's runs have different {what} "
                    f"({', '.join(sorted(seen))}); give each its own --model"
                )
        out.append(ModelRuns(spec, configs))
    return out


def load_policies(specs: Sequence[ModelRuns], env: Any) -> list[tuple[str, list[SB3Policy]]]:
    """``(label, one loaded policy per run)`` per policy, each run named by the label (default:
    the first run's ``algo:folder``, ``+N`` for N more seeds); repeated labels get ``#k``."""
    out, seen = [], {}
    for mr in specs:
        loaded = [load_model_policy(run, env)[0] for run in mr.spec.runs]
        more = len(loaded) - 1
        label = mr.spec.label or (loaded[0].name + (f"+{more}" if more else ""))
        seen[label] = seen.get(label, 0) + 1
        if seen[label] > 1:
            label = f"{label}#{seen[label]}"
        for m in loaded:
            m.name = label
        out.append((label, loaded))
    return out


def group_results(
    models: Sequence[tuple[str, list[SB3Policy]]],
    specs: Sequence[ModelRuns],
    results: Sequence[EvaluationResult],
) -> list[PolicyRuns]:
    """The flat ``results`` (every model run in order, then the scripted baselines) as one
    :class:`PolicyRuns` per policy."""
    grouped, k = [], 0
    for (label, runs), mr in zip(models, specs, strict=True):
        chunk = tuple(results[k : k + len(runs)])
        grouped.append(PolicyRuns(label, False, mr.spec.runs, chunk, mr.training_seeds))
        k += len(runs)
    return grouped + [PolicyRuns(r.policy, True, (r.policy,), (r,)) for r in results[k:]]
