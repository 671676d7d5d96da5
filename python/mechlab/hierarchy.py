"""The task hierarchy of eq. 8 from Python: tasks reduced to subspaces (Table I,
eq. 7) and solved by strict priority with the solver the built-in strategies use.

A level is ``(A_hat, rate)``: ``A_hat = S^T A`` (m x n) and the rate it asks for,
``S^T Lambda sigma~`` (m). ``solve(levels)`` returns a dict with ``qd_v`` (n), and per
level ``rank`` (what it received in the null space of the levels above) and
``residual`` (``|| rate - A_hat qd_v ||``).
"""

from dataclasses import dataclass

import numpy as np

from ._mechlab import solve as _solve

__all__ = ["Task", "solve", "wrench_jacobian", "translational", "rotational"]


def translational():
    """S = [I_3; 0]: the translational part of a Cartesian (pose or wrench) task."""
    return np.vstack([np.eye(3), np.zeros((3, 3))])


def rotational():
    """S = [0; I_3]: the rotational part of a Cartesian task."""
    return np.vstack([np.zeros((3, 3)), np.eye(3)])


def wrench_jacobian(jacobian, stiffness):
    """A of the wrench task (Table I): (J^T)^+ K, 6 x n, for J at q and the joint stiffness K."""
    return np.linalg.pinv(np.asarray(jacobian).T) * np.asarray(stiffness)[None, :]


@dataclass
class Task:
    """A task: its Jacobian A (d x n), subspace S (d x m, orthonormal columns), gain
    Lambda and error sigma~ (d); or, instead of the error, a desired rate (d)."""

    jacobian: np.ndarray
    subspace: np.ndarray
    gain: float = 1.0
    error: np.ndarray = None
    rate: np.ndarray = None

    def level(self):
        """(A_hat, rate) of eq. 7: (S^T A, S^T Lambda sigma~), or (S^T A, S^T rate)."""
        s = np.asarray(self.subspace, dtype=float)
        if s.ndim != 2 or not np.allclose(s.T @ s, np.eye(s.shape[1]), atol=1e-9):
            raise ValueError("the subspace S must have orthonormal columns")
        if (self.error is None) == (self.rate is None):
            raise ValueError("a task gives either its error or its rate")
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise ValueError(f"the gain must be positive and finite, not {self.gain}")
        wanted = self.gain * np.asarray(self.error, float) if self.rate is None else np.asarray(self.rate, float)
        return s.T @ np.asarray(self.jacobian, float), s.T @ wanted


def solve(levels, truncation=None, damping_onset=None, max_damping=None):
    """qd_v of the levels (``Task``s or ``(A_hat, rate)`` pairs), highest priority first.
    The pseudo-inverse settings default to those of the built-in hierarchy."""
    pairs = []
    for level in levels:
        a, r = level.level() if isinstance(level, Task) else level
        pairs.append((np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(r, dtype=float).reshape(-1)))
    return _solve(pairs, truncation=truncation, damping_onset=damping_onset, max_damping=max_damping)
