"""Progress bars of the long-running commands: one convention, shown on stderr by default
(``--no-progress`` turns them off), so that stdout stays what a pipe reads."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

__all__ = ["progress"]

T = TypeVar("T")


def progress(items: Iterable[T], desc: str, unit: str, shown: bool = True) -> Iterator[T]:
    """``items``, with a tqdm bar on stderr (``desc``, counted in ``unit``) when ``shown`` and
    tqdm is installed (the ``train`` extra); else ``items`` as they are."""
    if not shown:
        return iter(items)
    try:
        from tqdm import tqdm  # optional: tqdm
    except ImportError:
        return iter(items)
    return iter(tqdm(items, desc=desc, unit=unit, file=sys.stderr))
