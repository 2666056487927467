"""The paper's 2-DOF parallelogram five-bar (Fig. 8, eq. 14) with its environment, as one
Drake block: the rigid-body model of :mod:`systems.five_bar_dynamics` (geometry, dynamics,
parameters) integrated over each period with the contact law inside the step.

Environment (``contact``)
    The force ``f_env`` on the end effector comes from the environment's law evaluated at
    every integration stage (not from another block):

    * ``None``: free motion, ``f_env = 0``.
    * A :class:`~systems.compliant_contact.ContactParams`: a fixed surface (point ``p0``,
      outward normal ``n``) with ``f = max(0, k delta^p (1 + d deltadot) + c deltadot)``,
      ``delta = (p0 - x) . n``, ``deltadot = -xdot . n``, ``f_env = f n``.
    * A :class:`~systems.hand_contact.HandParams`: a hand that yields. Its displacement
      ``y`` along ``-n`` and rate ``ydot`` are two more states, ``m_h yddot = f - k_a y -
      c_a ydot``, touched through the skin ``f = max(0, k_s delta + c_s deltadot)`` with
      ``delta = (p0 - x) . n - y``; the hand starts at rest (``y = ydot = 0``, or ``hand0``).

    Moving surfaces (``moving_surface=True``, input ``surface_motion``): ``(r, rd)``, the
    displacement [m] along ``-n`` (away from the robot) of the fixed surface, or of the
    hand's rest position, from its placement, and its rate [m/s], sampled at ``t_k``
    (``systems.surface_motion``). Over the period the motion is ``r + rd tau`` (a
    first-order hold: exact for ramps; for a sinusoid of frequency ``w`` the error is
    ``r'' T^2 / 2``, 4 nm at 10 Hz and 0.2 mm amplitude). A surface then has ``delta = (p0 -
    x) . n - r``, ``deltadot = -xdot . n - rd``; a hand ``m_h yddot = f - k_a (y - r) - c_a
    (ydot - rd)``. Without the flag the surface stays at its placement (the same arithmetic
    as before the flag existed).

Ports
    inputs   ``tau_m`` (2)     motor torque commands [N m] (saturated to ``+-tau_max``)
             ``f_ext`` (2)     only with ``external_force=True``: an extra force on the end
                               effector [N] (workspace x, y), held over the period, e.g. a
                               contact closed through another block (not part of ``f_env``)
             ``surface_motion`` (2)  only with ``moving_surface=True``: ``(r, rd)`` above
    outputs  ``q`` (2)         motor angles [rad]                  (state outputs:
             ``qdot`` (2)      motor velocities [rad/s]              no feedthrough,
             ``x`` (2)         end-effector position, eq. (14) [m]   no Python callback)
             ``xdot`` (2)      end-effector velocity ``J qdot`` [m/s]
             ``f_env`` (2)     force of the environment on the end effector [N], the mean
                               over the last period (below); ``f_normal n``
             ``f_normal`` (1)  the force with which the robot presses the surface [N],
                               ``>= 0``, the mean over the last period (the paper's plotted
                               ``F_x`` when ``n = (-1, 0)``)
             ``hand`` (2)      the hand's ``(y, ydot)`` [m, m/s]; zeros without a hand

    Every output is a discrete-state group updated in the step (a state output costs
    nothing per step; a computed output would cost a Python callback). At ``t_k`` the state
    outputs hold ``q(t_k)`` etc. and ``f_env = (1/T) * integral of f_env over [t_{k-1},
    t_k]``: the impulse of the last period over ``T``, accumulated with the RK4 weights of
    the velocity update, so it is exactly the force that explains the model's momentum
    change over that period (what a reaction-force observer reconstructs), and a contact
    that rings within the period is averaged, not aliased. Zero at ``t = 0``. Set a
    consistent state with :meth:`FiveBarPlant.set_state`.

Discretization
    ``tau_m`` (and ``f_ext``) are held over each period ``T`` (zero-order hold: the
    amplifier applies the torque). The update integrates ``(q, qdot[, y, ydot])' = (qdot,
    qddot(q, qdot; tau_m, f_env(q, qdot[, y, ydot]))[, ydot, yddot])`` over ``T`` with the
    classical fourth-order Runge-Kutta method, the contact law evaluated at every stage:

    * Far from the surface, one RK4 step of the arm (four evaluations, as without a
      contact) and, for a released hand, one RK4 step of its linear oscillator. "Far" means
      that the surface cannot be reached within the step: ``delta + T max(deltadot, 0) +
      T^2 A < 0`` with ``A`` a bound of ``|delta''|`` (``T^2 A`` is twice the reach
      ``T^2 A / 2``: a margin): ``|x''| <= |J| |qddot| +
      l_max |qdot|^2``, ``|qddot| <= (2 tau_max + |g| (|a1| + |a2|) + tau_c1 + tau_c2 +
      b |qdot| + |kappa| |qdot|^2 + |J| |f_ext|) / lambda_min(M)`` evaluated at
      ``|qdot| + T |qddot|`` (the velocity the step may reach), plus the free hand's
      ``(k_a |y| + c_a |ydot|) / m_h``. With the defaults ``T^2 A`` is about 11 um at rest.
    * Otherwise ``N`` RK4 substeps of ``h = T / N``, the force evaluated at each of the
      ``4 N`` stages. The rule: ``omega_c h <= OMEGA_H_MAX = 0.2`` and
      ``gamma_c h <= RATE_H_MAX = 0.02``, with ``omega_c`` and ``gamma_c`` bounds of the
      contact's natural frequencies and damping rates (:func:`contact_rates`): for a fixed
      surface ``sqrt(k / m)`` and ``c / m``; for the hand ``omega_c^2 = k_s (1/m + 1/m_h) +
      k_a / m_h``, ``gamma_c = c_s (1/m + 1/m_h) + c_a / m_h``. ``m`` is a
      configuration-independent lower bound of the end effector's effective mass along any
      direction, ``min_q lambda_min(M) / (l1^2 + (l4 - l2)^2) = 0.0379 kg``
      (:meth:`FiveBarDynamics.normal_mass_bound`; the actual mass is 0.09-0.16 kg near the
      home pose, so the rule is 1.5-4x finer than needed there). Nonlinear laws use the slopes
      at 1000 N (:meth:`ContactParams.rate_bounds`). A contact whose rule needs more than
      ``MAX_SUBSTEPS = 1000`` substeps per period is refused at construction (ValueError
      naming the stiffness, the period and the limit).

    Accuracy of the rule. Within a resolved contact RK4's amplitude and phase errors per
    substep are ``(omega h)^6 / 144`` and ``(omega h)^5 / 120``: below 4e-5 over a
    contact half-period. The kinks dominate: the Kelvin-Voigt force jumps by ``c deltadot``
    at touch-down, and RK4's stage weights (1/6, 2/3, 1/6 at ``0, h/2, h``) misplace a jump
    inside a substep by at most ``h / 3`` of its impulse rate, a velocity error of at most
    ``c h / (3 m) v <= 0.007 v`` (``v`` the impact speed); the spring's slope kink at
    touch-down and at separation adds at most ``(omega h)^2 / 24 v <= 0.002 v`` each. So a
    bounce's coefficient of restitution is within ``(c h / (3 m) + (omega h)^2 / 12) / e``
    of the exact one (``tests/test_five_bar_plant.py`` checks it). Typical counts at 0.1 ms:
    metal preset 2, ``k = 1e6 N/m, c = 10 N s/m`` 3, fixed-hand preset 2, yielding hand 3.
    Cost of the whole update law at N = 1 (measured on the 2-core test machine, the laws as
    generated, below): about 7 us far from the surface, 11 us near it with one substep and
    7 us per further substep (11, 18 and 11 us with the laws called one by one).

    Why not hold the force? A force sampled from ``x[k]`` and held over the period acts as
    a negative damping ``k T / 2`` (``systems/compliant_contact.py``): a stiff, lightly
    damped wall (``k = 1e6 N/m``, ``c = 10 N s/m``: ``k T / 2 = 50 > c``) then gains energy
    and chatters. Evaluated at the stages the contact is part of the ODE, and RK4 with
    ``omega h <= 0.2`` has ``|R(i omega h)| = 1 - (omega h)^6 / 144``: no energy gain.
    Without a contact the step is not stiff: friction's ``T tau_c / (v_c M22) ~ 0.06`` is
    deep inside RK4's stability region; local error ``O(T^5)``, global ``O(T^4)`` (the energy
    drift of a free swing halves 16-fold per halving of ``T``; see
    ``tests/test_five_bar_multibody.py``).

    The update is one law, :func:`contact_update` (:func:`free_update` without a contact;
    laws of :mod:`systems.five_bar_dynamics`,
    :mod:`systems.five_bar_contact` and :mod:`systems.five_bar_kinematics`, one RK4
    function, :func:`~systems.five_bar_dynamics.rk4_step`, for the arm's step, the contact
    substeps and the free hand). What runs is generated once per plant from those laws'
    source (:mod:`systems.law_inlining`: the calls expanded, the constants bound, the same
    arithmetic and so the same results bit for bit): the arm's step and each contact
    substep as one function (``p.arm_step``, ``p.substep``) and the update law itself
    (:mod:`systems.laned_system`).

Lanes (``lanes = N``, :mod:`systems.laned_system`)
    Every port carries N independent scenarios, component-major (``tau_m``, ``f_ext`` and
    every 2-vector output ``2 N``, ``f_normal`` ``N``). ``params`` and ``contact`` are one
    value or one per lane (contacts all of one kind: all None, all fixed surfaces, or all
    hands; the period is shared). The law runs on floats at N = 1 and on length-N arrays at
    N > 1, and each lane takes exactly its one-lane plant's step:

    * the near/far rule is evaluated per lane (``near`` a boolean per lane): when every lane
      is near (far), every lane takes the contact substeps (the single RK4 step, and the
      released hand its RK4 step); when some are, the contact substeps run on every lane and
      the far lanes' step on the far lanes only, whose results replace theirs;
    * each lane has its own substep count ``n_i`` (from its own contact and model) and
      length ``h_i = T / n_i``: the loop runs ``max n_i`` substeps, from substep
      ``min n_i`` on only over the lanes that have not taken their ``n_i`` (their indices
      and constants gathered at construction), so each lane's arithmetic is its one-lane
      plant's.

    The lanes equal their one-lane plants to rounding (numpy's element-wise functions may
    differ from ``math``'s in the last bit: ``tanh`` and ``**`` on the test machine), and
    divergence errors name the lane.
"""

from __future__ import annotations

import math

import numpy as np

from systems import validation as v
from systems.compliant_contact import ContactParams, surface_constants, surface_gap
from systems.five_bar_contact import (MASS_MARGIN, MAX_SUBSTEPS, OMEGA_H_MAX,  # noqa: F401
                                       RATE_H_MAX, ContactRates, contact_rates,
                                       contact_step, contact_substep,
                                       reach_acceleration)
from systems.five_bar_dynamics import (Q_HOME, FiveBarDynamics, FiveBarParams,  # noqa: F401
                                       arm_derivative, coefficients, forced_arm_derivative,
                                       lane_subset, rk4_law, rk4_step, torque_limit)
from systems.five_bar_kinematics import forward_kinematics, jacobian, kinematics_trig
from systems.hand_contact import HandParams, hand_acceleration, hand_constants
from systems.laned_system import LanedSystem, laned_system
from systems.law_inlining import inline_law
from systems.lanes import lane_constant

NO_FORCE = (0.0, 0.0)
"""``f_ext`` of a plant without that input."""


def free_hand_derivative(state, hand, rd=None) -> tuple:
    """``d/dt (y, ydot)`` of the released hand (no skin force); with ``rd``, ``d/dt (y,
    ydot, r)``: its rest position ``r`` moving at ``rd``."""
    if rd is None:
        y, vy = state
        return vy, hand_acceleration(hand, 0.0, y, vy)
    y, vy, r = state
    return vy, hand_acceleration(hand, 0.0, y - r, vy - rd), rd


def free_update(p, tau_m, f_ext, q, qdot):
    """One period without a contact (module docstring, Discretization): the arm's RK4 step.
    Returns the new ``(qdot, q, x, xdot)``."""
    ops, arm = p.ops, p.arm
    t1, t2 = torque_limit(arm, ops, tau_m[0], tau_m[1])
    q1, q2, w1, w2 = arm_step(p, q[0], q[1], qdot[0], qdot[1], t1, t2, f_ext[0], f_ext[1])
    _, _, _, _, ox, oy, xd0, xd1 = kinematics_trig(arm.l1, arm.le, ops.sin(q1), ops.cos(q1),
                                                    ops.sin(q2), ops.cos(q2), w1, w2)
    x0, x1 = -ox, -oy
    return (w1, w2), (q1, q2), (x0, x1), (xd0, xd1)


def contact_update(p, tau_m, f_ext, q, qdot, x, xdot, f_normal, hand=None, motion=None):
    """One period with a surface or a hand (module docstring, Discretization): the near/far
    rule lane by lane, the contact substeps near it, the arm's (and the released hand's)
    RK4 step far from it. ``motion``: the ``surface_motion`` input ``(r, rd)`` of a plant
    with ``moving_surface`` (None: the surface at its placement). Returns the new ``(qdot,
    q, x, xdot, f_env, f_normal, hand)`` (None: a group left as it is; ``hand`` only with a
    hand, ``p.hand``)."""
    ops, T, arm, s = p.ops, p.period, p.arm, p.surface
    any_ = ops.any
    t1, t2 = torque_limit(arm, ops, tau_m[0], tau_m[1])
    ex, ey = f_ext
    q1, q2 = q
    w1, w2 = qdot
    if motion is None:
        y, vy = NO_FORCE if p.hand is None else hand
        hy, hvy = y, vy                        # the hand from its rest position
    else:
        r, rd = motion
        y, vy = (r, rd) if p.hand is None else hand   # a surface's displacement is given
        hy, hvy = y - r, vy - rd
    # May the surface be reached within this step? (module docstring, Discretization)
    delta, dd = surface_gap(s, s.p0x - x[0], s.p0y - x[1], xdot[0], xdot[1])
    delta, dd = delta - y, dd - vy
    acc = reach_acceleration(p, ops, w1, w2, ex, ey, hy, hvy)
    # delta(t) <= delta + max(dd, 0) t + acc t^2 / 2; the factor 2 on acc is a margin.
    near = delta + T * ops.maximum(dd, 0.0) + T * T * acc >= 0.0
    every = ops.all(near)
    fn = None                                  # the mean normal force: none near the surface
    if any_(near):
        if p.lanes > 1 and not every:          # the near lanes' substep counts
            sel = p.substeps[near]
            n_min, n_max = int(sel.min()), int(sel.max())
        else:
            n_min, n_max = p.n_min, p.n_max
        cq1, cq2, cw1, cw2, cy, cvy, imp = contact_step(
            p, ops, q1, q2, w1, w2, y, vy, t1, t2, ex, ey, n_min, n_max, motion)
        fn = imp / T
        f_env = (fn * s.nx, fn * s.ny)
    if every:
        q1, q2, w1, w2, y, vy = cq1, cq2, cw1, cw2, cy, cvy
    elif fn is None:                           # every lane far from the surface
        if p.hand is not None:
            y, vy = free_hand_step(p, y, vy, motion, p.hand)
        q1, q2, w1, w2 = arm_step(p, q1, q2, w1, w2, t1, t2, ex, ey)
    else:                                      # lanes only: the far lanes' step on those
        q1, q2, w1, w2, y, vy = far_lanes_step(
            p, ops, near, (cq1, cq2, cw1, cw2, cy, cvy), (q1, q2, w1, w2, y, vy), t1, t2,
            ex, ey, motion, (f_env[0], f_env[1], fn))
    _, _, _, _, ox, oy, xd0, xd1 = kinematics_trig(arm.l1, arm.le, ops.sin(q1), ops.cos(q1),
                                                    ops.sin(q2), ops.cos(q2), w1, w2)
    x0, x1 = -ox, -oy
    if fn is not None:
        f_normal = (fn,)
    elif any_(f_normal[0] != 0.0):             # the last period's force, now gone
        f_env, f_normal = NO_FORCE, (0.0,)
    else:
        f_env = f_normal = None
    return ((w1, w2), (q1, q2), (x0, x1), (xd0, xd1), f_env, f_normal,
            None if p.hand is None else (y, vy))


def far_lanes_step(p, ops, near, contact, start, t1, t2, ex, ey, motion, forces) -> tuple:
    """Lanes only, some near the surface and some far: the far lanes' arm step (and their
    released hand's) from ``start = (q1, q2, w1, w2, y, vy)`` written over the contact
    substeps' results ``contact`` (same order), and no force on them (``forces``, the
    arrays of ``f_env`` and ``f_normal``, zeroed there). Returns the new ``(q1, q2, w1,
    w2, y, vy)``."""
    far = np.flatnonzero(~near)
    cq1, cq2, cw1, cw2, cy, cvy = contact
    q1, q2, w1, w2, y, vy = start
    # The arm's step on every lane (the step generated for p.arm: lane by lane the same
    # arithmetic as on the far lanes alone, and cheaper than gathering their coefficients).
    step = arm_step(p, q1, q2, w1, w2, t1, t2, ex, ey)
    for c, v in zip((cq1, cq2, cw1, cw2), step):
        c[far] = v[far]
    if p.hand is not None:
        cy[far], cvy[far] = free_hand_step(
            p, y[far], vy[far], None if motion is None else
            (motion[0][far], motion[1][far]), lane_subset(p.hand, far))
        y, vy = cy, cvy
    for c in forces:
        c[far] = 0.0
    return cq1, cq2, cw1, cw2, y, vy


def free_hand_step(p, y, vy, motion, hand) -> tuple:
    """The released hand's RK4 step over the period (``hand``: ``p.hand`` or some of its
    lanes), its rest position moving as ``motion = (r, rd)`` (None: at the placement, where
    a hand at rest stays at rest and takes no step)."""
    if motion is None:
        if p.ops.any((y != 0.0) | (vy != 0.0)):
            y, vy = rk4_step(free_hand_derivative, (y, vy), p.period, hand)
        return y, vy
    y, vy, _ = rk4_step(free_hand_derivative, (y, vy, motion[0]), p.period, hand, motion[1])
    return y, vy


def arm_step(p, q1, q2, w1, w2, t1, t2, ex, ey) -> tuple:
    """One RK4 step over the period of the arm, every lane, no contact force; ``f_ext``
    only with that input (``p.external_force``). ``p.arm_step`` is the step generated for
    ``p.arm`` (:mod:`systems.law_inlining`): the same arithmetic as ``rk4_step``."""
    if p.external_force:
        return p.arm_step(forced_arm_derivative, (q1, q2, w1, w2), p.period, p.arm, p.ops,
                          t1, t2, ex, ey)
    return p.arm_step(arm_derivative, (q1, q2, w1, w2), p.period, p.arm, p.ops, t1, t2)


def free_update_unforced(p, tau_m, q, qdot):
    """:func:`free_update` without the ``f_ext`` input."""
    return free_update(p, tau_m, NO_FORCE, q, qdot)


def contact_update_unforced(p, tau_m, q, qdot, x, xdot, f_normal, hand=None):
    """:func:`contact_update` without the ``f_ext`` input."""
    return contact_update(p, tau_m, NO_FORCE, q, qdot, x, xdot, f_normal, hand)


def moving_contact_update(p, tau_m, f_ext, motion, q, qdot, x, xdot, f_normal, hand=None):
    """:func:`contact_update` of a plant with the ``surface_motion`` input."""
    return contact_update(p, tau_m, f_ext, q, qdot, x, xdot, f_normal, hand, motion)


def moving_contact_update_unforced(p, tau_m, motion, q, qdot, x, xdot, f_normal, hand=None):
    """:func:`moving_contact_update` without the ``f_ext`` input."""
    return contact_update(p, tau_m, NO_FORCE, q, qdot, x, xdot, f_normal, hand, motion)


def _pair(name, value) -> tuple[float, float]:
    try:
        a, b = (float(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is out of range: allowed two finite numbers") \
            from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"{name} = {value!r} is out of range: allowed two finite numbers")
    return a, b


def _lane_sequence(name, value, lanes, accept, allowed):
    """``value`` as one entry per lane: a single accepted value (every lane) or a list or
    tuple of ``lanes`` of them; ValueError naming ``name`` (and the lane) otherwise."""
    if isinstance(value, (list, tuple)):
        if len(value) != lanes:
            raise ValueError(f"{name} has {len(value)} entries: allowed {allowed} or one per "
                             f"lane (lanes = {lanes})")
        for i, x in enumerate(value):
            if not accept(x):
                raise ValueError(f"{name}[lane {i}] = {x!r} is out of range: allowed {allowed}")
        return tuple(value)
    if not accept(value):
        raise ValueError(f"{name} = {value!r} is out of range: allowed {allowed}"
                         + ("" if lanes == 1 else " or one per lane"))
    return (value,) * lanes


def _kind(contact) -> str:
    return ("none" if contact is None else
            "hand" if isinstance(contact, HandParams) else "surface")


def _substep_count(s) -> bool:
    return (not isinstance(s, bool) and isinstance(s, (int, np.integer))
            and 1 <= s <= MAX_SUBSTEPS)



@laned_system
class FiveBarPlant(LanedSystem):
    """``FiveBarPlant(params=None, *, contact=None, q0=None, period=1e-4,
    external_force=False, substeps=None, moving_surface=False, hand0=None, lanes=1)``: the
    five-bar of the module docstring,
    with its environment, as a discrete Drake system (float only).

    ``params`` defaults to ``FiveBarParams()``; ``q0`` is the default initial pose
    (``Q_HOME`` if omitted), with ``qdot = 0``. ``contact``: None (free motion), a
    :class:`~systems.compliant_contact.ContactParams` (a fixed surface) or a
    :class:`~systems.hand_contact.HandParams` (a hand that yields). ``external_force=True``
    adds the input ``f_ext``, ``moving_surface=True`` the input ``surface_motion``; ``hand0``
    is the hand's default ``(y, ydot)`` (2 or 2 N entries; zeros if omitted). ``substeps`` overrides the substep rule (tests; the rule's
    ``MAX_SUBSTEPS`` refusal applies to the rule only).

    Lanes (``lanes = N``): every port carries N scenarios, component-major (``tau_m``,
    ``f_ext``, ``q``, ``qdot``, ``x``, ``xdot``, ``f_env``, ``hand`` 2 N, ``f_normal`` N).
    ``params`` is one FiveBarParams (every lane) or a list of one per lane (masses, friction,
    torque limit, gravity, geometry may differ); ``contact`` one value or a list of one per
    lane, all of one kind (all None, all ContactParams, or all HandParams); ``q0`` 2 or 2 N
    entries; ``substeps`` an integer or one per lane.

    Attributes (the same types at every N): ``lane_params``, ``lane_dynamics`` (one
    :class:`FiveBarDynamics` per lane), ``lane_contacts``, ``contact_rates`` (the rule's
    :class:`ContactRates` per lane, None without a contact), ``substeps`` (a read-only int
    array, one count per lane), ``mobile`` (a hand), ``period``."""

    def _construct(self, params=None, *, contact=None, q0=None, period=v.DEFAULT_PERIOD,
                  external_force: bool = False, substeps=None, moving_surface: bool = False, hand0=None):
        N = self.lanes
        self.period = T = v.period(period)
        params = FiveBarParams() if params is None else params
        lane_params = _lane_sequence("params", params, N,
                                     lambda p: isinstance(p, FiveBarParams), "a FiveBarParams")
        contacts = _lane_sequence("contact", contact, N,
                                  lambda c: c is None or isinstance(c, (ContactParams,
                                                                        HandParams)),
                                  "None, a ContactParams or a HandParams")
        kinds = [_kind(c) for c in contacts]
        for i, k in enumerate(kinds):
            if k != kinds[0]:
                raise ValueError(
                    f"contact[lane {i}] = {contacts[i]!r} is out of range: allowed the kind of "
                    f"lane 0 ({kinds[0]}): every lane None, every lane a ContactParams, or "
                    "every lane a HandParams")
        kind = kinds[0]
        if moving_surface and kind == "none":
            raise ValueError("moving_surface = True is out of range without a contact: "
                             "allowed with a ContactParams or a HandParams contact")
        self.moving_surface = bool(moving_surface)
        self.mobile = mobile = kind == "hand"
        self.lane_params = lane_params
        self.lane_dynamics = dyns = tuple(FiveBarDynamics(p) for p in lane_params)
        self.lane_contacts = contacts
        q0 = self.initial_vector("q0", Q_HOME if q0 is None else q0, 2)

        # The substep rule, lane by lane.
        rates, counts = [], []
        for i, (d, c) in enumerate(zip(dyns, contacts)):
            r = None if c is None else contact_rates(d, c, T)
            if r is not None and r.substeps > MAX_SUBSTEPS and substeps is None:
                k = c.skin_stiffness if mobile else c.rate_bounds()[0]
                cd = c.skin_damping if mobile else c.rate_bounds()[1]
                lane = "" if N == 1 else f"[lane {i}]"
                raise ValueError(
                    f"contact{lane} stiffness = {k!r} N/m (damping {cd!r} N s/m) with period = "
                    f"{T!r} s needs {r.substeps} substeps per period: allowed at "
                    f"most MAX_SUBSTEPS = {MAX_SUBSTEPS} (omega h <= {OMEGA_H_MAX}, "
                    f"c h / m <= {RATE_H_MAX}, m = {r.mass:.4g} kg the arm's smallest "
                    "effective mass along n); use a shorter period or a softer contact")
            rates.append(r)
            counts.append(1 if r is None else r.substeps)
        if substeps is not None:
            if not isinstance(substeps, (list, tuple)) and not _substep_count(substeps):
                raise ValueError(f"substeps = {substeps!r} is out of range: allowed an "
                                 f"integer 1 <= substeps <= {MAX_SUBSTEPS}")
            counts = [int(s) for s in _lane_sequence(
                "substeps", substeps, N, _substep_count,
                f"an integer 1 <= substeps <= {MAX_SUBSTEPS}")]
        self.contact_rates = tuple(rates)
        self.substeps = np.array(counts, dtype=int)
        self.substeps.setflags(write=False)

        # What the law reads (floats at N = 1, length-N arrays at N > 1).
        constants = dict(arm=coefficients(lane_params), ops=self.ops, period=T, lanes=N,
                         external_force=bool(external_force), surface=None, hand=None,
                         n_min=min(counts), n_max=max(counts),
                         substeps=counts[0] if N == 1 else self.substeps,
                         h=lane_constant([T / n for n in counts]))
        if kind != "none":
            surfaces = [c.skin if mobile else c for c in contacts]
            constants["surface"] = surface_constants(surfaces)
            if mobile:
                constants["hand"] = hand_constants(contacts)
            # Lanes: the lanes still substepping at substep j >= min n, with their constants
            # and the substep generated for those (five_bar_contact.contact_substep).
            active = [None] * max(counts)
            for j in range(min(counts), max(counts)):
                idx = np.flatnonzero(self.substeps > j)
                sub = dict(arm=lane_subset(constants["arm"], idx),
                           surface=lane_subset(constants["surface"], idx),
                           hand=None if not mobile else lane_subset(constants["hand"], idx),
                           ops=self.ops, external_force=constants["external_force"])
                active[j] = (idx, sub["arm"], sub["surface"], sub["hand"],
                             constants["h"][idx], contact_substep(sub, self.moving_surface))
            constants["active"] = tuple(active)
            # The reach bound of the near/far rule (module docstring, Discretization).
            def reach(p, d):
                g = p.geometry
                return dict(sJ=math.hypot(g.l1, g.l_e), inv_lam=1.0 / d.mass_eigenvalue_bound(),
                            R0=(2.0 * p.tau_max + (abs(d.a1) + abs(d.a2))
                                * math.hypot(*p.gravity) + p.tau_c1 + p.tau_c2),
                            Bmax=max(p.b1, p.b2), kabs=abs(d.kappa), lmax=max(g.l1, g.l_e))
            rows = [reach(p, d) for p, d in zip(lane_params, dyns)]
            constants.update({name: lane_constant([r[name] for r in rows])
                              for name in rows[0]})
        # The laws each step calls most, generated once for these constants (their calls
        # expanded: at N = 1 the calls cost more than the arithmetic; systems.law_inlining).
        # (Lanes: the operations on constants alone are done here, once.)
        constants["arm_step"] = inline_law(
            rk4_law(4, 6 if external_force else 4),
            f=forced_arm_derivative if external_force else arm_derivative,
            a0=constants["arm"], a1=self.ops, numbers=("y", "h", "a2", "a3", "a4", "a5"),
            drop_zeros=True)
        if kind != "none":
            constants["substep"] = contact_substep(constants, self.moving_surface)
        for name, value in constants.items():
            self.declare_constant(name, value)

        self.tau_m = self.declare_input("tau_m", 2, check=True)
        self.f_ext = self.declare_input("f_ext", 2, check=True) if external_force else None
        self.surface_motion = (self.declare_input("surface_motion", 2, check=True)
                               if moving_surface else None)
        xs = [forward_kinematics(p.geometry, (q0[i], q0[N + i])) for i, p in
              enumerate(lane_params)]
        self._iq = self.declare_state("q", 2, q0, check=True)
        self._iqdot = self.declare_state("qdot", 2, 0.0, check=True)
        self._ix = self.declare_state("x", 2, np.concatenate([[x[0] for x in xs],
                                                             [x[1] for x in xs]]))
        self._ixdot = self.declare_state("xdot", 2, 0.0)
        self._if = self.declare_state("f_env", 2, 0.0)
        self._ifn = self.declare_state("f_normal", 1, 0.0)
        if hand0 is not None and not mobile:
            raise ValueError(f"hand0 = {hand0!r} is out of range: allowed None without a "
                             "HandParams contact")
        self._ihand = self.declare_state("hand", 2, 0.0 if hand0 is None else
                                         self.initial_vector("hand0", hand0, 2))
        self.q = self.declare_state_output("q", self._iq)
        self.qdot = self.declare_state_output("qdot", self._iqdot)
        self.x = self.declare_state_output("x", self._ix)
        self.xdot = self.declare_state_output("xdot", self._ixdot)
        self.f_env = self.declare_state_output("f_env", self._if)
        self.f_normal = self.declare_state_output("f_normal", self._ifn)
        self.hand = self.declare_state_output("hand", self._ihand)
        inputs = (self.tau_m,) if self.f_ext is None else (self.tau_m, self.f_ext)
        if kind == "none":
            self.declare_update(free_update if external_force else free_update_unforced,
                                inputs=inputs, states=(self._iq, self._iqdot),
                                writes=(self._iqdot, self._iq, self._ix, self._ixdot))
        else:                              # the hand's group only with a hand
            hand = (self._ihand,) if mobile else ()
            if moving_surface:
                law = moving_contact_update if external_force else moving_contact_update_unforced
                inputs = inputs + (self.surface_motion,)
            else:
                law = contact_update if external_force else contact_update_unforced
            self.declare_update(law, inputs=inputs,
                                states=(self._iq, self._iqdot, self._ix, self._ixdot,
                                        self._ifn) + hand,
                                writes=(self._iqdot, self._iq, self._ix, self._ixdot, self._if,
                                        self._ifn) + hand)

    def set_state(self, context, q, qdot=(0.0, 0.0), hand=(0.0, 0.0)) -> None:
        """Write ``q``, ``qdot``, the matching ``x``, ``xdot`` and the hand's ``(y, ydot)``
        into this plant's ``context`` (use ``GetMyMutableContextFromRoot`` inside a diagram).
        ``f_env`` and ``f_normal`` (the last period's mean force) are reset to zero. With
        lanes each argument has 2 entries (every lane) or 2 N (component-major); each lane's
        ``x``, ``xdot`` are its one-lane plant's."""
        N = self.lanes
        if N == 1:
            q, qdot, hand = _pair("q", q), _pair("qdot", qdot), _pair("hand", hand)
        qv, wv, hv = (self.initial_vector(name, val, 2).reshape(2, N) for name, val in
                      (("q", q), ("qdot", qdot), ("hand", hand)))
        xv, xdv = np.empty((2, N)), np.empty((2, N))
        for i, p in enumerate(self.lane_params):
            if not self.mobile and (hv[0, i] != 0.0 or hv[1, i] != 0.0):
                lane = "" if N == 1 else f"[lane {i}]"
                raise ValueError(f"hand{lane} = {(float(hv[0, i]), float(hv[1, i]))!r} is out "
                                 "of range: allowed (0, 0) without a HandParams contact")
            xv[:, i] = forward_kinematics(p.geometry, qv[:, i])
            xdv[:, i] = jacobian(p.geometry, qv[:, i]) @ wv[:, i]
        for group, value in ((self._iq, qv), (self._iqdot, wv), (self._ix, xv),
                             (self._ixdot, xdv), (self._if, np.zeros(2 * N)),
                             (self._ifn, np.zeros(N)), (self._ihand, hv)):
            context.SetDiscreteState(group, np.reshape(value, -1))


def five_bar_sdf_path() -> str:
    """Path of ``systems/models/five_bar.sdf``, the open-tree MultibodyPlant model of the
    same linkage (for cross-checks and drawing)."""
    from pathlib import Path
    return str(Path(__file__).resolve().parent / "models" / "five_bar.sdf")
