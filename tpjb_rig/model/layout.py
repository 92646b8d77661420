"""Which slice of a state vector is which DOF: displacements, velocities, pad tilts delta, tilt rates (Eqs 5-7).

One layout serves both state vectors of the model: the integrated modal state [q, q', delta, delta'] (n_q modal
coordinates, no tilt block when the pads are locked) and the physical state [U, U', delta, delta'] handed out by
the steppers (n_q = n_dof, tilts always present). Everything else asks it instead of hard-coding offsets.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class StateLayout:
    """[q (n_q), q' (n_q), delta (n_bearings, n_pads), delta' (n_bearings, n_pads)] in one float vector."""

    n_q: int          # modal coordinates q, or the physical DOFs U
    n_pads: int       # pads per bearing with a tilt DOF (0 when pads are locked)
    n_bearings: int = 2

    @classmethod
    def physical(cls, n_dof: int, n_pads: int, n_bearings: int = 2) -> "StateLayout":
        """Layout of a physical state [U, U', delta, delta'] (every pad has its tilt entry, locked or not)."""
        return cls(n_q=n_dof, n_pads=n_pads, n_bearings=n_bearings)

    @property
    def n_tilts(self) -> int:
        """Length of the delta block (and of the delta' block)."""
        return self.n_bearings * self.n_pads

    @property
    def q(self) -> slice:
        """q (modal) or U (physical)."""
        return slice(0, self.n_q)

    @property
    def qd(self) -> slice:
        """q' (modal) or U' (physical)."""
        return slice(self.n_q, 2 * self.n_q)

    @property
    def delta(self) -> slice:
        """Pad tilts delta, bearing-major (bearing b, pad k at delta.start + b n_pads + k)."""
        a = 2 * self.n_q
        return slice(a, a + self.n_tilts)

    @property
    def delta_dot(self) -> slice:
        """Pad tilt rates delta', same order as delta."""
        a = 2 * self.n_q + self.n_tilts
        return slice(a, a + self.n_tilts)

    @property
    def blocks(self) -> tuple[slice, slice, slice, slice]:
        """(q, q', delta, delta'): the four blocks of different units."""
        return self.q, self.qd, self.delta, self.delta_dot

    @property
    def size(self) -> int:
        return 2 * self.n_q + 2 * self.n_tilts
