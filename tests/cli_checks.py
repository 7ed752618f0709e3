"""Checks shared by the tests of ``ucpr`` command-line errors, and the tiny PPO config the
training-command tests train with."""

from __future__ import annotations

import contextlib
import sys
import tracemalloc
import warnings
from collections.abc import Callable, Iterator

import pytest

from ucpr_gym.cli import main

#: A PPO config small enough for a test to train in seconds (2 envs, one 128-step update).
TINY_PPO = {
    "n_timesteps": 128,
    "n_envs": 2,
    "normalize": True,
    "n_steps": 64,
    "batch_size": 64,
    "n_epochs": 1,
    "policy_kwargs": {"net_arch": [8]},
}


def usage_error(tmp_path, capsys, argv):
    """Run ``ucpr *argv --out tmp_path/out.csv`` and check that it is a usage error: exit code
    2, one line on stderr without a traceback, and no output or temporary file left behind.

    Returns:
        The error line.
    """
    out = tmp_path / "out.csv"
    with pytest.raises(SystemExit) as exc:
        sys.exit(main([*argv, "--out", str(out)]))
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "Traceback" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(("out", ".out"))) == []
    return err


def exit2(fn, argv, capsys) -> str:
    """Run ``fn(argv)`` (a command's ``main``) and check that it exits 2 with one line on
    stderr and no traceback; returns that line."""
    try:
        code = fn(argv)
    except SystemExit as exc:  # argparse errors
        code = exc.code
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert err and "\n" not in err and "Traceback" not in err, err
    return err


def peak_traced_bytes(fn: Callable[[], object]) -> int:
    """The peak of the memory Python allocates (tracemalloc) while ``fn()`` runs."""
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@contextlib.contextmanager
def exec_after_fork() -> Iterator[None]:
    """Around a ``subprocess`` call with a ``preexec_fn`` (which forks: no posix_spawn then).
    Once a test of the SBX framework has imported JAX into this pytest process, JAX's at-fork
    hook warns that a forked child of a multithreaded process may deadlock; the child here only
    calls ``setrlimit``/``signal`` and execs, so that warning does not apply to it."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", r"os\.fork\(\) was called", RuntimeWarning)
        yield
