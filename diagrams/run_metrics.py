"""The metrics of a run, computed once per control period without keeping any signal: the
numbers a sweep reports per run (``diagrams.sweep``).

Definitions (``t_k`` the samples of the run, ``f = f_env_x`` the true contact force with
the robot pushing positive, ``F = f_cmd_x``; the same on a run's CSV and in a sweep):

    contact_time       first ``t_k`` with ``f > 0`` (NaN if none)
    contact_velocity   ``(x_k - x_k-1) / T`` at that sample (NaN if none)
    peak_force         largest ``f``
    final_force_error  mean of ``f - F`` over the samples with ``t_k >= duration - 0.1 s``
    y_max_dev          largest ``|y - y_cmd|``
    overshoot          largest ``(f - F) / |F|`` over ``t_k >= t_switch`` (NaN if the run
                       ends before ``t_switch``): the overshoot after the switch
    settling_time      from the contact to the first sample after which ``|f - F| <= 5 % |F|``
                       holds on every sample up to the end of the run (NaN if the last sample
                       is outside the band or there is no contact)
    diverged           1 if the run stopped on a diverging signal, else 0

A second impact, after the contact is lost in the constrained phase (a hand that withdraws
after ``t_switch``):

    reimpact_time      first ``t_k >= t_switch`` with ``f > 0`` after a sample ``t_j >=
                       t_switch`` with ``f = 0`` that followed the first contact (NaN if the
                       contact is never lost and regained after the switch)
    reimpact_velocity  ``(x_k - x_k-1) / T`` at that sample: the second contact velocity
    reimpact_peak_force largest ``f`` over ``[reimpact_time, reimpact_time + 50 ms]``
                       (:data:`REIMPACT_WINDOW`, the claims' impact window)

The safety metrics, against ISO/TS 15066:2016 Annex A (``systems.iso_ts_15066``) for the
body region ``surface.body_region`` (:func:`body_region_of`; default the hands and fingers):

    quasi_static_force mean of ``f`` over the constrained phase as the run logs it
                       (``phase = 2``: contact held, ``D_a = 0``; the paper's phase after the
                       contact transient, ISO/TS 15066's quasi-static contact) (NaN if none)
    impact_energy      the work the robot does on the surface during the first impact's
                       compression, ``sum 1/2 (f_k + f_k-1) (x_k - x_k-1)`` (trapezoidal
                       ``int f dx``) over the samples from the first contact on while
                       ``f_k > 0`` and ``x_k > x_k-1`` (it ends at the first sample where
                       either fails) [J] (NaN if no contact). Measured, not the body model's
                       ``1/2 mu v^2``: it holds for any surface (the metal object, a hand
                       that yields) and includes what the drive pushes in during the
                       compression, while ``1/2 mu v^2`` would restate ``impact_speed``
                       through the body model (it equals ``F_max^2 / (2 k)`` exactly at
                       ``v_max_iso``)
    effective_mass     the robot's effective mass along the contact normal at the first
                       contact, ``m_R = 1 / (n^T J M^-1 J^T n)`` [kg] at the logged ``(x, y)``
                       of that sample (``FiveBarDynamics.normal_mass_at``, the true plant's
                       ``M``; ``n`` along x, the surfaces' normal) (NaN if no contact)
    impact_speed       ``contact_velocity``
    v_max_iso          ``F_max / sqrt(mu k)``, ``mu = (1/m_R + 1/m_H)^-1``: ISO/TS 15066's
                       permissible speed with the region's transient force ``F_max``,
                       spring constant ``k`` and effective mass ``m_H`` [m/s]
    within_pfl         1 if ``impact_speed <= v_max_iso`` and ``peak_force <= F_max``, else 0
                       (NaN if no contact: no impact to judge)
    pfl_margin         ``1 - impact_speed / v_max_iso``

:func:`metrics_of_columns` computes them from a run's columns (a CSV); :class:`RunMetrics`
is a LeafSystem that accumulates them for N lanes at once as the run goes, reading the
``signals`` port of ``diagrams.fig6`` at every period, its running values kept as
discrete state in the Context (so one built diagram runs in several contexts at once); both
step the same law, :func:`metrics_step`.
"""

from __future__ import annotations

import math

import numpy as np

from diagrams.fig6 import SIGNAL_COLUMNS
from systems import validation as v
from systems.five_bar_dynamics import FiveBarDynamics, FiveBarParams
from systems.iso_ts_15066 import DEFAULT_REGION, body_region, permissible_speed
from systems.laned_system import LanedSystem, laned_system
from systems.lanes import SCALAR_OPS

SAFETY_METRICS = ("quasi_static_force", "impact_energy", "effective_mass", "impact_speed",
                  "v_max_iso", "within_pfl", "pfl_margin")
"""The metrics judged against ISO/TS 15066 (``peak_force`` is one of them too)."""
REIMPACT_METRICS = ("reimpact_time", "reimpact_velocity", "reimpact_peak_force")
"""The second impact after a contact lost in the constrained phase."""
METRICS = ("contact_time", "contact_velocity", "peak_force", "final_force_error", "y_max_dev",
           "overshoot", "settling_time", "diverged") + SAFETY_METRICS + REIMPACT_METRICS
REIMPACT_WINDOW = 0.05
"""The window after the second contact over which ``reimpact_peak_force`` is taken [s]."""
CONTACT_NORMAL = (1.0, 0.0)
"""The direction of ``effective_mass``: along x, the pushing direction (every surface of
``diagrams.scenario`` faces the robot with normal ``-x``; the mass is even in ``n``)."""
FINAL_WINDOW = 0.1
"""The window at the end of a run over which ``final_force_error`` is averaged [s]."""
SETTLE_BAND = 0.05
"""The relative band of ``settling_time``."""

_X, _Y, _F, _FCMD, _YCMD, _PHASE = (SIGNAL_COLUMNS.index(c) for c in
                                    ("x", "y", "f_env_x", "f_cmd_x", "y_cmd", "phase"))
CONSTRAINED = 2.0
"""The logged phase of the constrained phase (``systems.phase_switcher``)."""


RUNNING = ("contact_time", "contact_velocity", "peak", "err_sum", "err_count", "y_dev",
           "overshoot", "last_outside", "x_prev", "t_last", "x_contact", "y_contact",
           "f_prev", "stroke", "energy", "qs_sum", "qs_count", "lost", "reimpact_time",
           "reimpact_velocity", "reimpact_peak")
"""The running values of the metrics, per lane (one discrete-state component each):
``last_outside`` is the last sample outside the settling band after the contact, ``x_prev``
and ``f_prev`` the previous sample's x and f (NaN before the first sample), ``x_contact``,
``y_contact`` the pose at the first contact, ``stroke`` 0 before the first contact, 1 in
its compression, 2 after it, ``energy`` the work of that compression so far (NaN before
the contact), ``qs_sum`` / ``qs_count`` the force summed over the constrained phase,
``lost`` 1 once the contact was lost after ``t_switch`` (before a second impact)."""

RUNNING_START = (math.nan, math.nan, -math.inf, 0.0, 0.0, 0.0, -math.inf, math.nan, math.nan,
                 math.nan, math.nan, math.nan, math.nan, 0.0, math.nan, 0.0, 0.0, 0.0,
                 math.nan, math.nan, -math.inf)


def settle_band(f_cmd):
    """The settling band around the command ``F``: ``|f - F| <= SETTLE_BAND |F|``."""
    return SETTLE_BAND * abs(f_cmd)


def metrics_step(p, t, signals, acc):
    """The running values after the sample at ``t`` (``signals`` the rows of
    :data:`SIGNAL_COLUMNS`, ``acc`` those of :data:`RUNNING`, each a float or one per lane).
    ``p``: ``period`` [s], ``t_final_window`` (the start of the final window), ``t_switch``,
    ``ops`` (``systems.lanes``: floats at one lane, arrays at N; the maxima are written as
    ``where(b > a, b, a)``, so a NaN ``b`` leaves ``a``)."""
    ops = p.ops
    where, isnan, any_ = ops.where, ops.isnan, ops.any
    (ct, cv, peak, es, ec, yd, ov, lo, xp, _, x_c, y_c, fp, stroke, energy, qs, qc, lost, rt,
     rv, rpeak) = acc
    x, y, f, fc, y_cmd, phase = (signals[i] for i in (_X, _Y, _F, _FCMD, _YCMD, _PHASE))
    T = p.period
    after = t >= p.t_switch - 0.5 * T
    touching = f > 0.0
    dx = x - xp
    speed = dx / T                                     # NaN at the first sample (no x_prev)
    err = f - fc
    touched = ops.not_(isnan(ct))
    # The second impact: the contact lost after the switch (once touched), then regained.
    # (Each ``if any_(...)`` skips updates that would change no lane.)
    no_reimpact = isnan(rt)
    re = no_reimpact & (lost == 1.0) & touching
    if any_(re):
        rv = where(re, speed, rv)
        rt = where(re, t, rt)
    lost = where(after & touched & (f <= 0.0) & no_reimpact, 1.0, lost)
    if not ops.all(isnan(rt)):
        window = t <= rt + REIMPACT_WINDOW + 0.5 * T
        rpeak = where(window & (f > rpeak), f, rpeak)
    first = isnan(ct) & touching
    if any_(first):
        cv = where(first, speed, cv)
        ct = where(first, t, ct)
        x_c = where(first, x, x_c)
        y_c = where(first, y, y_c)
        energy = where(first, where(isnan(xp), math.nan, 0.0), energy)
    # The first impact's compression: from the first contact while f > 0 and x advances.
    compressing = first | (stroke == 1.0)
    if any_(compressing):
        advancing = compressing & touching & (x > xp)
        energy = where(advancing, energy + 0.5 * (f + fp) * dx, energy)
        stroke = where(advancing, 1.0, where(compressing, 2.0, stroke))
    constrained = phase == CONSTRAINED
    qs = qs + where(constrained, f, 0.0)
    qc = qc + constrained
    final = t >= p.t_final_window
    es = es + err * final
    ec = ec + final
    nonzero = fc != 0.0
    rel = where(nonzero, err / where(nonzero, abs(fc), 1.0), math.nan)
    ov = where(after & (rel > ov), rel, ov)
    outside = (touched | first) & (abs(err) > settle_band(fc))     # touched by now
    lo = where(outside, t, lo)
    dev = abs(y - y_cmd)
    return (ct, cv, where(f > peak, f, peak), es, ec, where(dev > yd, dev, yd), ov, lo,
            x, where(True, t, ct), x_c, y_c, f, stroke, energy, qs, qc, lost, rt, rv, rpeak)
    # ^ t in every lane


def safety_metrics(contact_speed: float, peak: float, pose, region, dynamics) -> dict:
    """The ISO/TS 15066 metrics of one lane (:data:`SAFETY_METRICS` but the two averaged
    ones): ``pose`` the ``(x, y)`` at the first contact (NaN if none), ``region`` a
    ``systems.iso_ts_15066.BodyRegion``, ``dynamics`` the plant's ``FiveBarDynamics``."""
    m_r = math.nan
    if not math.isnan(pose[0]):
        m = dynamics.normal_mass_at(pose, CONTACT_NORMAL)
        m_r = math.nan if m is None else m
    v_max = math.nan if math.isnan(m_r) else permissible_speed(region, m_r)
    if math.isnan(contact_speed) or math.isnan(v_max):
        within = math.nan
    else:
        within = int(contact_speed <= v_max and peak <= region.transient_force)
    return {"effective_mass": m_r, "impact_speed": contact_speed, "v_max_iso": v_max,
            "within_pfl": within, "pfl_margin": 1.0 - contact_speed / v_max}


def metrics_result(acc, period: float, covers_switch, regions, dynamics,
                   diverged=None) -> list[dict]:
    """Each lane's metrics (:data:`METRICS`) from its running values (after the last
    sample); ``regions`` and ``dynamics``: each lane's ``BodyRegion`` and
    ``FiveBarDynamics`` (the effective mass is evaluated here, once per run)."""
    (ct, cv, peak, es, ec, yd, ov, lo, _, t_last, x_c, y_c, _, _, energy, qs,
     qc, _, rt, rv, rpeak) = (np.atleast_1d(np.asarray(c, dtype=float)) for c in acc)
    n = len(peak)
    with np.errstate(invalid="ignore", divide="ignore"):
        quasi = np.where(qc > 0, qs / np.where(qc > 0, qc, 1.0), math.nan)
    settle = np.where(np.isnan(ct), math.nan,
                      np.where(np.isnan(lo), 0.0, lo + period - ct))
    settle = np.where(lo == t_last, math.nan, settle)
    with np.errstate(invalid="ignore", divide="ignore"):
        final = np.where(ec > 0, es / np.where(ec > 0, ec, 1.0), math.nan)
    over = np.where(covers_switch, ov, math.nan)
    return [{"contact_time": float(ct[i]), "contact_velocity": float(cv[i]),
             "peak_force": float(peak[i]), "final_force_error": float(final[i]),
             "y_max_dev": float(yd[i]), "overshoot": float(over[i]),
             "settling_time": float(settle[i]),
             "diverged": 0 if diverged is None else int(diverged[i]),
             "quasi_static_force": float(quasi[i]), "impact_energy": float(energy[i]),
             "reimpact_time": float(rt[i]), "reimpact_velocity": float(rv[i]),
             "reimpact_peak_force": float(rpeak[i]) if rpeak[i] > -math.inf else math.nan,
             **safety_metrics(float(cv[i]), float(peak[i]), (float(x_c[i]), float(y_c[i])),
                              regions[i], dynamics[i])} for i in range(n)]


def _window_start(duration: float, period: float) -> float:
    return duration - FINAL_WINDOW - 0.5 * period


def body_region_of(scenario) -> str:
    """The body region a scenario's surface stands for, ``surface.body_region`` (validated
    by the scenario's schema against ``systems.iso_ts_15066.BODY_REGIONS``)."""
    return scenario.surface.body_region


def _lanes_of(name: str, value, lanes: int) -> list:
    """``value`` for every lane: one value or a list of one per lane."""
    if isinstance(value, (list, tuple)):
        if len(value) != lanes:
            raise ValueError(f"{name} has {len(value)} entries: allowed one value or one "
                             f"per lane (lanes = {lanes})")
        return list(value)
    return [value] * lanes


def _regions(body_regions, lanes: int) -> list:
    names = _lanes_of("body_region", body_regions, lanes)
    return [body_region(r, "body_region" if lanes == 1 else f"body_region[lane {i}]")
            for i, r in enumerate(names)]


def _dynamics(plant, lanes: int) -> tuple:
    params = _lanes_of("plant", FiveBarParams() if plant is None else plant, lanes)
    for i, prm in enumerate(params):
        if not isinstance(prm, FiveBarParams):
            raise ValueError(f"plant[lane {i}] = {prm!r} is not allowed: allowed a "
                             "systems.five_bar_dynamics.FiveBarParams")
    return tuple(FiveBarDynamics(prm) for prm in params)


def accumulate(t, columns: dict, duration: float, t_switch: float, period: float,
               body_region: str = DEFAULT_REGION, plant=None) -> dict:
    """The metrics of one run from its columns (``t`` and :data:`SIGNAL_COLUMNS`, e.g. a CSV
    read back), by the same :func:`metrics_step` as :class:`RunMetrics`. ``body_region``:
    the ISO/TS 15066 region the surface stands for; ``plant``: the true plant's
    ``FiveBarParams`` (default ``FiveBarParams()``), for ``effective_mass``."""
    regions, dynamics = _regions(body_region, 1), _dynamics(plant, 1)
    from types import SimpleNamespace
    p = SimpleNamespace(period=period, t_final_window=_window_start(duration, period),
                        t_switch=float(t_switch), ops=SCALAR_OPS)
    samples = np.array([np.asarray(columns[c], dtype=float) for c in SIGNAL_COLUMNS]).T
    acc = RUNNING_START
    for tk, signals in zip(np.asarray(t, dtype=float).tolist(), samples.tolist()):
        acc = metrics_step(p, tk, signals, acc)
    return metrics_result(acc, period, duration >= t_switch - 0.5 * period, regions,
                          dynamics)[0]


def metrics_of_columns(columns: dict, scenario) -> dict:
    """The metrics of a single run's columns (``ExperimentResult.columns`` or a CSV)."""
    return accumulate(columns["t"], columns, scenario.duration, scenario.phase.t_switch,
                      scenario.period, body_region_of(scenario),
                      scenario.plant.five_bar_params())


@laned_system
class RunMetrics(LanedSystem):
    """``RunMetrics(period, duration, t_switch, body_region=DEFAULT_REGION, plant=None,
    lanes=1)``: a sink that accumulates the metrics of every lane of a (laned) Fig. 6
    diagram (``t_switch`` a scalar or one per lane; ``body_region`` a name of
    ``systems.iso_ts_15066.BODY_REGIONS`` and ``plant`` a ``FiveBarParams``, the true
    plant's, each one value or one per lane). Input ``signals`` (8 N,
    :data:`SIGNAL_COLUMNS` component-major). Its periodic
    update at ``t_k`` adds the sample at ``t_k`` to the running values (:data:`RUNNING`,
    discrete state); the last sample of a run, at ``duration``, is added by :meth:`finish`
    (no update happens at the end time). :func:`run_metrics_for` builds it for scenarios."""

    def _construct(self, period, duration, t_switch, body_region=DEFAULT_REGION, plant=None):
        self.period = T = v.period(period)
        self.regions = tuple(_regions(body_region, self.lanes))
        self.dynamics = _dynamics(plant, self.lanes)
        self.duration = v.positive("duration", duration)
        self.declare_parameters(t_switch=(t_switch, v.nonnegative))
        self.declare_constant("period", T)
        self.declare_constant("t_final_window", _window_start(self.duration, T))
        self.declare_constant("t_switch", self.p.t_switch)
        self.declare_constant("ops", self.ops)
        self.covers_switch = self.duration >= self.parameters.t_switch - 0.5 * T
        self.signals = self.declare_input("signals", len(SIGNAL_COLUMNS))
        self._acc = self.declare_state("running", len(RUNNING),
                                       np.repeat(RUNNING_START, self.lanes), finite=False)
        self.declare_update(metrics_step, inputs=(self.signals,), states=(self._acc,),
                            writes=(self._acc,), time=True)

    def finish(self, context) -> list[dict]:
        """Each lane's metrics at the end of a run: the running values in ``context`` (this
        block's own, at the end time) with the final sample added (nothing is stored)."""
        acc = context.get_discrete_state(self._acc).get_value().reshape(len(RUNNING), -1)
        signals = self.signals.Eval(context).reshape(len(SIGNAL_COLUMNS), -1)
        if self.lanes == 1:                      # floats, as the update's law sees them
            acc, signals = acc[:, 0].tolist(), signals[:, 0].tolist()
        acc = metrics_step(self.p, context.get_time(), signals, acc)
        return metrics_result(acc, self.period, self.covers_switch, self.regions,
                              self.dynamics)


def run_metrics_for(scenarios) -> RunMetrics:
    """The :class:`RunMetrics` of the lanes of a Fig. 6 diagram built for ``scenarios``."""
    S = list(scenarios)
    s0 = S[0]
    if len(S) == 1:
        return RunMetrics(s0.period, s0.duration, s0.phase.t_switch, body_region_of(s0),
                          s0.plant.five_bar_params())
    return RunMetrics(s0.period, s0.duration, [s.phase.t_switch for s in S],
                      [body_region_of(s) for s in S], [s.plant.five_bar_params() for s in S],
                      lanes=len(S))
