"""A residual on a cascade distilled from the privileged oracle (teacher-student DAgger):
:func:`train_students` (one run per seed) and the pieces it is made of. The command is ``ucpr
oracle-student`` (:mod:`ucpr_gym.cli.oracle_student`, whose docstring describes the method and
the run folder)."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path

from ucpr_gym.errors import CliError
from ucpr_gym.training.oracle.distillation import (
    DEFAULT_CONFIG,
    ENV_ID,
    RIDGE,
    STUDENT_BASES,
    VALIDATION_SEED,
    check_seeds,
    train_student,
)
from ucpr_gym.training.oracle.labels import collect_student_data
from ucpr_gym.training.sb3.regression import fit_linear_actor

__all__ = [
    "DEFAULT_CONFIG",
    "ENV_ID",
    "STUDENT_BASES",
    "VALIDATION_SEED",
    "collect_student_data",
    "fit_linear_actor",
    "train_student",
    "train_students",
]


def train_students(
    config: Path,
    seeds: Sequence[int],
    episodes: int,
    dagger_rounds: int,
    dagger_episodes: int,
    epochs: int,
    log_folder: Path,
    lr: float,
    command: str = "",
    ridge: float = RIDGE,
    teacher_forget: Sequence[str] = (),
    progress: bool = False,
) -> Iterator[Path]:
    """:func:`train_student` once per seed; yields each run folder when it is saved. Every
    seed's episode range is checked (disjoint, below the validation seeds) before the first
    run starts."""
    n_total = episodes + dagger_rounds * dagger_episodes
    for a, b in zip(sorted(seeds), sorted(seeds)[1:], strict=False):
        if b < a + n_total:
            raise CliError(f"--seeds: runs {a} and {b} would share episode seeds ({n_total} each)")
    for seed in seeds:
        check_seeds(seed, n_total)
    for seed in seeds:
        yield train_student(
            config,
            seed,
            episodes,
            dagger_rounds,
            dagger_episodes,
            epochs,
            log_folder,
            lr,
            command,
            ridge=ridge,
            teacher_forget=teacher_forget,
            progress=progress,
        )
