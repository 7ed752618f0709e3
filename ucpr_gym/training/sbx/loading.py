"""Loading an SBX ``model.zip``, which keeps its weights in pickled entries.

SBX saves through SB3's ``save``, but its policy is a flax module whose parameters live in the
cloudpickled ``policy`` entry of the zip's ``data`` (its ``pytorch_variables.pth`` is empty), so
unlike an SB3 zip (:mod:`~ucpr_gym.training.sb3.model_zip`) it cannot be loaded without
unpickling, and unpickling runs whatever code the file names. :func:`load_sbx_model` therefore
loads one only when the user says they trust it: the environment variable
:data:`TRUST_VARIABLE` set to ``1`` (for your own runs); otherwise it refuses in one line.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ucpr_gym.errors import CliError

__all__ = ["TRUST_VARIABLE", "load_sbx_model", "sbx_pickles_trusted"]

#: ``UCPR_TRUST_MODEL_PICKLES=1``: load SBX model zips (pickles) — only files you would run.
TRUST_VARIABLE = "UCPR_TRUST_MODEL_PICKLES"


def sbx_pickles_trusted() -> bool:
    """Whether :data:`TRUST_VARIABLE` is set to ``1``."""
    return os.environ.get(TRUST_VARIABLE, "") == "1"


def load_sbx_model(
    cls: type, path: Path, env: Any = None, device: str = "cpu", trusted: bool = False
) -> Any:
    """``cls.load(path, env)`` for an SBX algorithm class, refused (CliError, one line naming
    the file and the variable) unless ``trusted`` (a file this process wrote: ``ucpr tune``
    validating its own trial) or :func:`sbx_pickles_trusted`."""
    if not (trusted or sbx_pickles_trusted()):
        raise CliError(
            f"{path}: an SBX model.zip keeps its weights in pickled entries, which can run code; "
            f"set {TRUST_VARIABLE}=1 to load one you trust (your own runs)"
        )
    return cls.load(str(path), env=env, device=device)
