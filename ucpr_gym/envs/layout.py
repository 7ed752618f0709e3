"""Named observation layouts: one definition per env gives the names, slices and size.

A layout is an ordered list of groups, each a name and the names of its entries::

    layout = ObservationLayout([("err", ("err_x", "err_y", "err_z")), ("phase", ("sin", "cos"))])
    layout.names        # ('err_x', 'err_y', 'err_z', 'sin', 'cos')
    layout.slices       # {'err': slice(0, 3), 'phase': slice(3, 5)}
    layout.size         # 5

The observation code writes each group into ``obs[..., layout.slices[group]]``, so the
index table of an env's docstring and every consumer of the observation read one source.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["XYZ", "CABLES", "ObservationLayout", "lookahead_group"]

#: Suffixes of a Cartesian triple and of a per-cable triple.
XYZ = ("x", "y", "z")
CABLES = ("1", "2", "3")


class ObservationLayout:
    """Ordered, named groups of observation entries (see the module docstring)."""

    def __init__(self, groups: Sequence[tuple[str, Sequence[str]]]):
        names: list[str] = []
        slices: dict[str, slice] = {}
        for group, entries in groups:
            if group in slices:
                raise ValueError(f"observation group {group!r} appears twice")
            slices[group] = slice(len(names), len(names) + len(entries))
            names.extend(entries)
        if len(set(names)) != len(names):
            raise ValueError(f"observation entry names are not unique: {names}")
        self.names: tuple[str, ...] = tuple(names)
        self.slices: dict[str, slice] = slices
        self.size = len(names)

    @staticmethod
    def triple(group: str, suffixes: Sequence[str] = XYZ) -> tuple[str, tuple[str, ...]]:
        """A group ``group`` of entries ``group_<suffix>``."""
        return group, tuple(f"{group}_{s}" for s in suffixes)

    def __repr__(self) -> str:
        return f"ObservationLayout({', '.join(self.slices)}; size {self.size})"


def lookahead_group(horizon_s: float) -> str:
    """The group name of the lookahead at ``horizon_s``, e.g. ``lookahead_0.1s``."""
    return f"lookahead_{horizon_s:g}s"
