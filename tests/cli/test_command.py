"""The shared command runner: a deprecation the package raises reaches the command's user."""

from __future__ import annotations

import subprocess
import sys

import pytest

from ucpr_gym.baselines.registry import canonical_baseline_name
from ucpr_gym.errors import UcprDeprecationWarning

# A library module (not __main__) asks for the deprecated name, as the commands' code does.
_LIBRARY_CALL = (
    "from ucpr_gym.baselines.registry import canonical_baseline_name\n"
    "from ucpr_gym.cli.command import run_guarded\n"
    "def call():\n"
    "    exec(compile('canonical_baseline_name(\"pid\")', 'lib.py', 'exec'),\n"
    "         {'__name__': 'lib', 'canonical_baseline_name': canonical_baseline_name})\n"
)


def test_the_package_deprecations_are_deprecation_warnings():
    with pytest.warns(DeprecationWarning, match="'pid' is deprecated; use 'integral'"):
        assert canonical_baseline_name("pid") == "integral"
    assert issubclass(UcprDeprecationWarning, DeprecationWarning)


@pytest.mark.parametrize("runner", [False, True])
def test_in_a_fresh_process_only_the_runner_shows_it(runner):
    """Python's default filters drop a DeprecationWarning raised outside __main__; the
    runner's filter is what makes it visible."""
    body = "run_guarded(lambda: call() or 0, 'ucpr x')" if runner else "call()"
    out = subprocess.run(
        [sys.executable, "-c", _LIBRARY_CALL + body], capture_output=True, text=True, check=True
    )
    assert ("'pid' is deprecated; use 'integral'" in out.stderr) is runner
