"""The singularity check of the five-bar's Jacobian (eq. 15), written once for every block
that inverts it (the workspace observer, the reaction-force observer, the nominal
acceleration control).

For the five-bar ``|det J(q)| = l1 (l4 - l2) |cos(q1 - q2)|``, so the check
``|det J| >= singularity_tolerance l1 (l4 - l2)`` rejects the poses where ``J^-1`` amplifies
by more than ``1 / singularity_tolerance``; the torques computed there would be huge or NaN.
A block raises :class:`SingularJacobianError` naming itself, its input ``q``, the time and
(with lanes) the first singular lane.
"""

from __future__ import annotations

import numpy as np

from systems import validation as v
from systems.five_bar_kinematics import FiveBarGeometry, jacobian_scalar
from systems.lanes import SCALAR_OPS

DEFAULT_SINGULARITY_TOLERANCE = 1e-3
"""Smallest ``|det J| / (l1 (l4 - l2))`` accepted (``|cos(q1 - q2)|`` for the five-bar); below it
``J^-1`` amplifies by more than 1000 and the torques are meaningless."""


class SingularJacobianError(ValueError):
    """The input ``q`` puts the five-bar at (or too near) a singular configuration."""


def singularity_tolerance(value) -> float:
    """``singularity_tolerance`` as a float in ``(0, 1)``; ValueError naming it otherwise."""
    tol = v.as_float("singularity_tolerance", value)
    if not 0.0 < tol < 1.0:
        raise ValueError(f"singularity_tolerance = {value!r} is out of range: allowed "
                         "0 < singularity_tolerance < 1")
    return tol


def smallest_determinant(geometry: FiveBarGeometry, tolerance: float) -> float:
    """``det_min = tolerance l1 (l4 - l2)``: the smallest ``|det J|`` accepted."""
    return singularity_tolerance(tolerance) * geometry.l1 * geometry.l_e


def check_determinant(det, det_min, who: str, q1, q2, t: float, ops=SCALAR_OPS) -> None:
    """Raise :class:`SingularJacobianError` unless ``|det| >= det_min`` (NaN fails) in every
    lane (floats with ``SCALAR_OPS``; length-N arrays with ``ARRAY_OPS``, the error then
    names the first singular lane)."""
    if not ops.all(ops.abs(det) >= det_min):
        _singular(det, det_min, who, q1, q2, t, ops)


def _singular(det, det_min, who, q1, q2, t, ops) -> None:
    """The error of :func:`check_determinant` (apart: the law's test is one line)."""
    ok = ops.abs(det) >= det_min
    lane = None
    if ops is not SCALAR_OPS:
        lane = int(np.flatnonzero(~np.asarray(ok))[0])
        q1, q2, det = q1[lane], q2[lane], det[lane]
        det_min = det_min if np.ndim(det_min) == 0 else det_min[lane]
    where = "" if lane is None else f" in lane {lane}"
    raise SingularJacobianError(
        f"{who}: input 'q' = {[float(q1), float(q2)]!r} at t = {t:.4f} s{where} is a singular "
        f"configuration of the five-bar: |det J(q)| = {abs(float(det))!r} < {float(det_min)!r} "
        "(singularity_tolerance x l1 (l4 - l2))")


def checked_jacobian(geometry: FiveBarGeometry, q1, q2, det_min, who: str, t: float,
                     ops=SCALAR_OPS) -> tuple:
    """``(j00, j01, j10, j11, det)`` of ``J(q)`` (eq. 15, scalar form: floats, or length-N
    arrays with ``ARRAY_OPS``), after :func:`check_determinant`."""
    j00, j01, j10, j11 = jacobian_scalar(geometry, q1, q2, ops)
    det = j00 * j11 - j01 * j10
    check_determinant(det, det_min, who, q1, q2, t, ops)
    return j00, j01, j10, j11, det


def solve_J(Jparts: tuple, r0, r1) -> tuple:
    """``J^-1 r`` from :func:`checked_jacobian`'s parts."""
    j00, j01, j10, j11, det = Jparts
    return (j11 * r0 - j01 * r1) / det, (j00 * r1 - j10 * r0) / det


def solve_J_transpose(Jparts: tuple, r0, r1) -> tuple:
    """``J^-T r`` from :func:`checked_jacobian`'s parts."""
    j00, j01, j10, j11, det = Jparts
    return (j11 * r0 - j10 * r1) / det, (j00 * r1 - j01 * r0) / det
