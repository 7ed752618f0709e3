"""Import pybullet without its start-up chatter.

PyBullet prints "pybullet build time: ..." on import and "argv[0]=" on each DIRECT connect,
straight to the C file descriptors; CLIs promise one-line error messages and clean output, so
both are sent to /dev/null here. Every module of ``ucpr_gym.sim`` imports pybullet from here.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

__all__ = ["BulletClient", "pybullet", "quiet_fds"]


@contextlib.contextmanager
def quiet_fds() -> Iterator[None]:
    """Redirect the process's stdout and stderr file descriptors to /dev/null."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    saved = []
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
    except OSError:
        yield
        return
    try:
        for fd in (1, 2):
            try:
                saved.append((fd, os.dup(fd)))
                os.dup2(devnull, fd)
            except OSError:
                pass
        yield
    finally:
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


with quiet_fds():
    import pybullet
    from pybullet_utils.bullet_client import BulletClient
