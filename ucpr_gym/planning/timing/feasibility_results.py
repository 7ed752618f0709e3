"""Results of the plan feasibility checks: one :class:`Violation` per limit, the
:class:`PlanFeasibility` of a plan and the :class:`PlanInfeasibleError` naming the worst one."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PlanFeasibility", "PlanInfeasibleError", "Violation"]

_TOL = 1e-9  # relative slack on every limit (round-off, not engineering margin)


@dataclass(frozen=True)
class Violation:
    """The worst sample of one checked quantity.

    Attributes:
        quantity: "cable tension", "winch speed", "winch acceleration", "mast angle rate" or
            "mast height rate".
        time_s: when (reference clock).
        segment: 1-based index of the given path segment being run then.
        actuator: cable (or mast) number 1..3.
        value: the needed value (signed; tension in N, rates in SI units).
        limit: the bound it is compared with (T_min or T_max for a tension, else the magnitude
            limit).
        unit: unit of ``value`` and ``limit``.
        speed_factor: the uniform speed factor at which this quantity just fits (0: no speed
            fits, e.g. a static tension outside the range).
    """

    quantity: str
    time_s: float
    segment: int
    actuator: int
    value: float
    limit: float
    unit: str
    speed_factor: float

    @property
    def violated(self) -> bool:
        return self.speed_factor < 1.0 - _TOL

    @property
    def who(self) -> str:
        """ "cable 2" or "mast 2"."""
        return f"{'mast' if self.quantity.startswith('mast') else 'cable'} {self.actuator}"

    def describe(self) -> str:
        where = f"{self.who} at t={self.time_s:.3f} s (segment {self.segment})"
        if self.quantity == "cable tension":
            kind = "below T_min" if self.value < self.limit else "above T_max"
            return f"{where}: T={self.value:.3f} N {kind}={self.limit:g} N"
        return (
            f"{where}: |{self.quantity}|={abs(self.value):.4g} {self.unit} above the limit "
            f"{self.limit:g} {self.unit}"
        )


@dataclass(frozen=True)
class PlanFeasibility:
    """Result of :func:`feasibility`.

    Attributes:
        checks: the worst sample of every checked quantity (violated or not), the most limiting
            (smallest speed factor) first.
        speed_factor: the uniform speed factor at which every limit just holds (≥ 1: feasible).
        n_samples: size of the grid checked.
    """

    checks: tuple[Violation, ...]
    speed_factor: float
    n_samples: int

    @property
    def feasible(self) -> bool:
        return self.speed_factor >= 1.0 - _TOL

    @property
    def violations(self) -> tuple[Violation, ...]:
        return tuple(c for c in self.checks if c.violated)

    @property
    def worst(self) -> Violation:
        return self.checks[0]


class PlanInfeasibleError(ValueError):
    """A plan needs more than some actuator can give.

    The fields repeat the worst violation (times, not sample indices): ``quantity``, ``time_s``,
    ``segment``, ``actuator``, ``value``, ``limit``, ``unit`` and the uniform ``speed_factor``
    that would make the whole plan feasible; ``result`` is the full :class:`PlanFeasibility`.
    """

    def __init__(self, result: PlanFeasibility, speed: float = 1.0):
        self.result = result
        w = result.worst
        self.quantity, self.time_s, self.segment = w.quantity, w.time_s, w.segment
        self.actuator, self.value, self.limit, self.unit = w.actuator, w.value, w.limit, w.unit
        self.speed_factor = result.speed_factor
        if result.speed_factor > 0:
            fix = (
                f"every limit holds at speed factor {result.speed_factor:.4g} "
                f"(--speed {speed * result.speed_factor:.5g})"
            )
        else:
            fix = (
                "no slower speed is feasible: at rest the tension there is outside the range "
                "(the path leaves the static tension-feasible workspace)"
            )
        others = [v.quantity for v in result.violations[1:]]
        also = f"; also violated: {', '.join(others)}" if others else ""
        super().__init__(f"infeasible {w.quantity}: {w.describe()}; {fix}{also}")
