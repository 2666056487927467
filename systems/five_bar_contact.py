"""The contact inside the five-bar plant's integration step (:mod:`systems.five_bar_plant`):
the substep rule (:func:`contact_rates`), the reach bound of the near/far rule
(:func:`reach_acceleration`), and the RK4 substeps (:func:`contact_step`) of the ODE
whose force is the contact law evaluated at every stage (:func:`surface_derivative`,
:func:`hand_derivative`). The
laws are the ones of :mod:`systems.five_bar_dynamics` (the arm),
:mod:`systems.five_bar_kinematics` (eqs. 14-15), :mod:`systems.compliant_contact` (the
force) and :mod:`systems.hand_contact` (the hand), called here; floats or lanes through
``ops``."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from systems.compliant_contact import contact_force, surface_gap
from systems.five_bar_dynamics import arm_dynamics, rk4_law
from systems.five_bar_kinematics import kinematics_trig
from systems.hand_contact import HandParams, hand_acceleration
from systems.law_inlining import inline_law

# --- Contact inside the step ----------------------------------------------------------------

OMEGA_H_MAX = 0.2
"""Substep rule: ``omega_c h <= 0.2`` for the contact's largest natural frequency."""
RATE_H_MAX = 0.02
"""Substep rule: ``gamma_c h <= 0.02`` for the contact's largest damping rate ``c / m``."""
MAX_SUBSTEPS = 1000
"""Most substeps per period the plant accepts (4000 model evaluations per period)."""


@dataclass(frozen=True)
class ContactRates:
    """Bounds of the contact's linearized dynamics (:func:`contact_rates`)."""
    mass: float       # lower bound of the end effector's effective mass along n [kg]
    omega: float      # upper bound of the natural frequencies [rad/s]
    rate: float       # upper bound of the damping rates c / m [1/s]
    substeps: int     # substeps per period from OMEGA_H_MAX and RATE_H_MAX


MASS_MARGIN = 0.5
"""The fraction of the effective mass at the surface's point that the substep rule assumes."""


def contact_rates(dynamics, contact, period: float) -> ContactRates:
    """The substep rule of the module docstring, without the ``MAX_SUBSTEPS`` check.

    Fixed surface, slopes ``(k, c)`` (:meth:`ContactParams.rate_bounds`):
    ``omega = sqrt(k / m)``, ``gamma = c / m``. Hand: the skin couples the end effector and
    the hand mass and the arm holds the hand, and the trace bounds the largest eigenvalue of
    ``M^-1 K`` (and of ``M^-1 C``): ``omega^2 = k_s (1/m + 1/m_h) + k_a / m_h``,
    ``gamma = c_s (1/m + 1/m_h) + c_a / m_h``. Every eigenvalue ``lambda`` of the contact's
    linearization then has ``|lambda| <= max(omega, gamma)``. ``m`` is the arm's effective
    mass along the normal where the contact happens, at the surface's point ``p0``, times
    :data:`MASS_MARGIN` (the effective mass changes by far less within the millimetres a
    contact penetrates or a hand yields), and never below the pose-independent
    :meth:`FiveBarDynamics.normal_mass_bound`."""
    surface = contact.skin if isinstance(contact, HandParams) else contact
    at = dynamics.normal_mass_at(surface.p0, surface.n)
    m = dynamics.normal_mass_bound()
    if at is not None:
        m = max(m, MASS_MARGIN * at)
    if isinstance(contact, HandParams):
        inv = 1.0 / m + 1.0 / contact.hand_mass
        omega = math.sqrt(contact.skin_stiffness * inv + contact.arm_stiffness
                          / contact.hand_mass)
        rate = contact.skin_damping * inv + contact.arm_damping / contact.hand_mass
    else:
        k, c = contact.rate_bounds()
        omega, rate = math.sqrt(k / m), c / m
    n = max(1, math.ceil(period * omega / OMEGA_H_MAX - 1e-9),
            math.ceil(period * rate / RATE_H_MAX - 1e-9))
    return ContactRates(m, omega, rate, n)


def reach_acceleration(p, ops, w1, w2, ex, ey, y, vy):
    """A bound of ``|delta''|`` over the coming period [m/s^2] (the plant's Discretization):
    ``|x''| <= |J| |qddot| + l_max |qdot|^2`` with ``|qddot|`` bounded at ``|qdot| + T
    |qddot|``, plus the free hand's ``(k_a |y| + c_a |ydot|) / m_h`` (with a hand,
    ``p.hand``)."""
    abs_, T = ops.abs, p.period
    inv_lam, sJ, B, K = p.inv_lam, p.sJ, p.Bmax, p.kabs
    R = p.R0 + sJ * (abs_(ex) + abs_(ey))
    aw1, aw2 = abs_(w1), abs_(w2)
    dw = T * inv_lam * (R + B * (aw1 + aw2) + K * (aw1 * aw1 + aw2 * aw2))
    aw1 = aw1 + dw
    aw2 = aw2 + dw
    w_sq = aw1 * aw1 + aw2 * aw2
    acc = sJ * inv_lam * (R + B * (aw1 + aw2) + K * w_sq) + p.lmax * w_sq
    hand = p.hand
    if hand is not None:
        acc = acc + (hand.arm_stiffness * abs_(y) + hand.arm_damping * abs_(vy)) \
            / hand.hand_mass
    return acc


def surface_derivative(state, arm, surface, ops, t1, t2, ex, ey) -> tuple:
    """``d/dt (q1, q2, qdot1, qdot2, impulse)``: the arm (coefficients ``arm``) pressing a
    fixed surface, with the contact force ``f`` of ``surface`` at this state, saturated
    torques ``t`` and external force ``e`` held; the impulse's rate is ``f``."""
    q1, q2, w1, w2, _ = state
    s1, c1, s2, c2 = ops.sin(q1), ops.cos(q1), ops.sin(q2), ops.cos(q2)
    J = kinematics_trig(arm.l1, arm.le, s1, c1, s2, c2, w1, w2, surface.p0x, surface.p0y)
    _, _, _, _, dx, dy, xd0, xd1 = J
    delta, deltadot = surface_gap(surface, dx, dy, xd0, xd1)
    f = contact_force(surface, ops, delta, deltadot)
    r = arm_dynamics(arm, ops, s1, c1, s2, c2, w1, w2, t1, t2, J, ex + f * surface.nx,
                     ey + f * surface.ny)
    return w1, w2, r[0], r[1], f


def hand_derivative(state, arm, skin, hand, ops, t1, t2, ex, ey, r=0.0, rd=0.0) -> tuple:
    """``d/dt (q1, q2, y, qdot1, qdot2, ydot, impulse)``: the arm and the hand (``hand``),
    touching through the skin (``skin``, at ``p0 - y n``): the contact force ``f`` at this
    state, saturated torques ``t`` and external force ``e`` held; the impulse's rate is
    ``f``. The hand's rest position is ``r`` along ``-n``, moving at ``rd`` (0: the
    placement). ``hand = None``: a surface whose displacement ``y`` is prescribed, moving at
    the constant rate ``ydot`` over the step (``yddot = 0``: the surface's first-order
    hold)."""
    q1, q2, y, w1, w2, vy, _ = state
    s1, c1, s2, c2 = ops.sin(q1), ops.cos(q1), ops.sin(q2), ops.cos(q2)
    J = kinematics_trig(arm.l1, arm.le, s1, c1, s2, c2, w1, w2, skin.p0x, skin.p0y)
    _, _, _, _, dx, dy, xd0, xd1 = J
    delta, deltadot = surface_gap(skin, dx, dy, xd0, xd1)
    f = contact_force(skin, ops, delta - y, deltadot - vy)
    a = arm_dynamics(arm, ops, s1, c1, s2, c2, w1, w2, t1, t2, J, ex + f * skin.nx,
                     ey + f * skin.ny)
    if hand is None:
        return w1, w2, vy, a[0], a[1], 0.0, f
    return w1, w2, vy, a[0], a[1], hand_acceleration(hand, f, y - r, vy - rd), f


def moving_hand_derivative(state, arm, skin, hand, ops, t1, t2, ex, ey, rd) -> tuple:
    """:func:`hand_derivative` with the hand's rest position ``r`` as an eighth state
    component, moving at ``rd`` (held over the step)."""
    return hand_derivative(state[:7], arm, skin, hand, ops, t1, t2, ex, ey, state[7],
                           rd) + (rd,)


def stage_law(hand, moving: bool):
    """The derivative :func:`contact_step` integrates: :func:`surface_derivative` (a fixed
    surface), :func:`hand_derivative` (a hand, or a moving surface with ``hand = None``) or
    :func:`moving_hand_derivative` (a hand whose rest position moves)."""
    if not moving:
        return surface_derivative if hand is None else hand_derivative
    return hand_derivative if hand is None else moving_hand_derivative


def contact_substep(p, moving: bool):
    """One RK4 substep of :func:`stage_law`'s law, ``step(f, state, h, *args)`` with ``args``
    as :func:`contact_step` passes them, generated once for the constants ``p`` (``arm``,
    ``surface``, ``hand``, ``ops``) by :func:`systems.law_inlining.inline_law`: the law's
    calls expanded into the step, the same arithmetic (at N = 1 the calls cost more than
    the arithmetic)."""
    f = stage_law(p["hand"], moving)
    consts = (p["arm"], p["surface"]) + (() if f is surface_derivative else (p["hand"],))
    k = {surface_derivative: 5, hand_derivative: 7, moving_hand_derivative: 8}[f]
    m = len(consts) + 5 + (f is moving_hand_derivative)
    consts = consts + (p["ops"],)
    bound = {f"a{i}": c for i, c in enumerate(consts)}
    if not p["external_force"]:            # f_ext = (0, 0): its terms drop out
        e = len(consts) + 2                # after the constants, t1 and t2
        bound.update({f"a{e}": 0.0, f"a{e + 1}": 0.0})
    return inline_law(rk4_law(k, m), numbers=["y", "h"] + [f"a{i}" for i in range(m)],
                      drop_zeros=True, f=f, **bound)


def contact_step(p, ops, q1, q2, w1, w2, y, vy, t1, t2, ex, ey, n_min, n_max,
                 motion=None) -> tuple:
    """``n`` RK4 substeps of length ``h = T / n`` (``p.substeps``, ``p.h``: each lane's own)
    of :func:`surface_derivative` (or, with a hand, :func:`hand_derivative`). Returns
    ``(q1, q2, qdot1, qdot2, y, ydot, impulse)``, the impulse being the RK4 quadrature of
    the normal force over the period (the weights of the velocity update: exactly the
    momentum the force gave in the discrete model); ``y``, ``ydot`` stay as given without a
    hand.

    ``motion = (r, rd)``: the surface's (or the hand's rest position's) displacement along
    ``-n`` at the step's start and its rate, held over the step. A moving surface takes
    :func:`hand_derivative` without a hand (``y = r``, ``ydot = rd``, prescribed); a moving
    hand :func:`moving_hand_derivative` (``r`` an eighth component, ``r' = rd``).

    Lanes: the loop runs ``n_max`` substeps; from substep ``n_min`` on only the lanes that
    have not yet taken their own ``n`` step (``p.active[j]``: their indices and constants,
    gathered at construction), so that each lane takes exactly its one-lane substeps (at
    one lane ``n_min = n_max = n``).

    Each substep is :func:`contact_substep`'s, generated at construction for its lanes'
    constants (``p.substep``, the last element of ``p.active[j]``)."""
    hand = p.hand
    extra = ()
    f = stage_law(hand, motion is not None)
    if motion is None and hand is None:
        state, args = (q1, q2, w1, w2, 0.0), (p.arm, p.surface)
    elif motion is None or hand is None:    # hand None: the displacement is prescribed
        state, args = (q1, q2, y, w1, w2, vy, 0.0), (p.arm, p.surface, hand)
    else:
        state, args = (q1, q2, y, w1, w2, vy, 0.0, motion[0]), (p.arm, p.surface, hand)
        extra = (motion[1],)
    args = args + (ops, t1, t2, ex, ey) + extra
    for j in range(n_max):
        if j < n_min:                      # every lane still substepping
            state = p.substep(f, state, p.h, *args)
        else:                              # lanes only: those with n > j
            idx, arm, surface, hand_j, h, step = p.active[j]
            sub_args = (arm, surface) if len(args) == 7 else (arm, surface, hand_j)
            sub = step(f, tuple(c[idx] for c in state), h, *sub_args, ops, t1[idx], t2[idx],
                       take_lanes(ex, idx), take_lanes(ey, idx),
                       *(take_lanes(e, idx) for e in extra))
            for c, v in zip(state, sub):
                c[idx] = v
    if len(state) == 5:
        q1, q2, w1, w2, imp = state
    else:
        q1, q2, y, w1, w2, vy, imp = state[:7]
    return q1, q2, w1, w2, y, vy, imp


def take_lanes(value, idx):
    """The lanes ``idx`` of a per-lane array (a scalar stays as it is)."""
    return value[idx] if isinstance(value, np.ndarray) else value
