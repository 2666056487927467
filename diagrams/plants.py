"""The robot of Fig. 6 (the five-bar with its environment) as a second plant: Drake's
``MultibodyPlant`` of the closed parallelogram under SAP (:mod:`systems.five_bar_multibody`),
with the ports of the closed-form :class:`systems.five_bar_plant.FiveBarPlant`, built from a
scenario.

Signal flow (``AddNamedSystem`` names)::

    tau_m --> motor_torque_and_friction --generalized_force--> plant (MultibodyPlant, SAP)
                     ^ state                                    | state, contact_results
                     +------------------------------------------+
       plant.state --> select_q, select_qdot, select_hand (MatrixGain) --> q, qdot, hand
       plant.state --> end_effector_motion --> split_x_xdot (Demultiplexer) --> x, xdot
       plant.contact_results (sampled) --> environment_force --> split_f_env_normal
                                                                   --> f_env, f_normal

Ports of :func:`build_multibody_robot`'s diagram (the names and meaning of FiveBarPlant's)
    input    ``tau_m`` (2)     motor torque commands [N m] (saturated to ``+-tau_max`` by the
                               plant's law), sampled at ``t_k`` and held over the period
    outputs  ``q`` (2)         motor angles ``(theta1, theta2)`` [rad]
             ``qdot`` (2)      motor velocities [rad/s]
             ``x`` (2)         end-effector position [m]: P on link 4 from the tree's
                               angles (eq. 14 of ``q`` when the loop closure holds; within
                               1e-8 m in the tests)
             ``xdot`` (2)      end-effector velocity [m/s] (P's velocity on link 4)
             ``f_env`` (2)     force of the environment ON the end effector [N], from
                               Drake's contact results: the force of the last period
                               (the plant's sampled port; zero at ``t = 0``)
             ``f_normal`` (1)  ``f_env . n >= 0`` [N], the pressing force
             ``hand`` (2)      the hand's displacement from rest along ``-n`` (+x) and its
                               rate [m, m/s]; zeros without a hand
    No output has feedthrough from ``tau_m``: q, qdot, x, xdot and hand read the plant's
    state at ``t_k``, f_env and f_normal its sampled contact results. The default state is
    ``q0`` (``Q_HOME`` unless given) at rest, the hand at rest;
    :func:`set_multibody_default_state` writes another start into a context, and
    :func:`multibody_rest_torque` gives the torques that hold a pose (a controller's
    ``tau_rest``). The diagram clones (``Clone()``), and the clone runs bit for bit.

Discretization
    Everything at ``scenario.period``: the MultibodyPlant's discrete step (SAP, first order:
    a semi-implicit Euler step with the contact, the constraint and the joint damping
    implicit, gravity, Coriolis and force elements explicit), the friction law at the
    step's start. The closed-form plant integrates with RK4 (fourth order), so the two
    differ by ``O(T)`` in free motion.

Where it departs from the closed-form plant
    * The contact is SAP's Kelvin-Voigt point contact (spring at the step's start, damper
      implicit: :func:`systems.five_bar_multibody.sap_relaxation_time`) instead of RK4
      substeps with the law at every stage; a damping below ``k T`` cannot be had (it is
      ``k T``, with a warning). SAP finds a contact from the configuration at the step's
      start, so a touch-down shows in ``f_env`` one period later than in the closed form
      (whose substeps find it inside the step). Measured under a gravity-compensated
      constant push from home (1.5 N onto the metal surface, 0.3 N onto the hand, 1.5 s at
      0.1 ms): contact time within one period (7e-4 relative), mean contact force within
      1e-4, peak within 9e-4 of the closed-form plant.
    * The parallelogram is closed by a compliant constraint, not by construction.
    * Coulomb friction is explicit (refused where that would not be stable).
    * A contact too stiff to resolve at the period (SAP's near-rigid regime, ``k T^2 >
      4 pi^2 m`` roughly) is refused; the closed-form plant substeps it instead (up to its
      ``MAX_SUBSTEPS``).
    * Only the scenario's structure the model file has: the link lengths and centres of
      mass of ``systems/models/five_bar_closed.sdf``; one scenario per diagram (no lanes).

Cost
    About 225 us of CPU per step for the robot alone (no loggers; 295 us with all seven
    outputs logged), of which the bare MultibodyPlant with its contact geometry takes
    120-140 us and the Python torque block's callback from inside the plant's step most of
    the rest; the closed-form plant takes 20-28 us (drake 1.51.1, 2 shared cores).
"""

from __future__ import annotations


import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, MatrixGain

from diagrams.scenario import Scenario
from systems.compliant_contact import ContactParams
from systems.five_bar_contact import contact_rates
from systems.hand_contact import HandParams
from systems.five_bar_dynamics import Q_HOME, FiveBarDynamics, FiveBarParams
from systems.five_bar_kinematics import forward_kinematics
from systems.five_bar_multibody import (HAND_JOINT, TREE_MAP, EndEffectorMotion,
                                        EnvironmentForce, MotorTorqueAndFriction,
                                        add_environment, contact_geometry, check_explicit_friction, model_text)

OUTPUTS = ("q", "qdot", "x", "xdot", "f_env", "f_normal", "hand")
"""The output ports, in FiveBarPlant's order."""

PLANT = "five_bar_plant (with contact)"
"""The name of the plant block (closed form) or subdiagram (multibody) in the robot."""


def home_position(scenario: Scenario) -> np.ndarray:
    """End-effector position at the home pose ``Q_HOME`` [m]."""
    return forward_kinematics(scenario.plant.five_bar_params().geometry, Q_HOME)


def contact_params(scenario: Scenario, x_home):
    """The ``ContactParams`` (fixed object) or ``HandParams`` (yielding hand) of the
    scenario's surface, ``gap`` beyond ``x_home`` along +x, facing the robot (normal
    ``(-1, 0)``: pushing is along +x)."""
    s = scenario.surface
    p0, n = (float(x_home[0]) + s.gap, float(x_home[1])), (-1.0, 0.0)
    if s.model == "yielding_hand":
        return HandParams(p0=p0, n=n, skin_stiffness=s.stiffness, skin_damping=s.damping,
                          hand_mass=s.hand_mass, arm_stiffness=s.arm_stiffness,
                          arm_damping=s.arm_damping)
    return ContactParams(p0=p0, n=n, stiffness=s.stiffness, damping=s.damping,
                         hc_dissipation=s.hc_dissipation, exponent=s.exponent)


def plant_substeps(scenario: Scenario) -> int:
    """The closed-form plant's RK4 substeps per period for the scenario's contact (its
    rule, :func:`systems.five_bar_contact.contact_rates`, with the surface placed from the
    scenario's own home position; 1 on the multibody plant): what a lane costs in a laned
    step, apart from the part every lane pays."""
    if scenario.plant.model == "multibody":
        return 1
    dynamics = FiveBarDynamics(scenario.plant.five_bar_params())
    return contact_rates(dynamics, contact_params(scenario, home_position(scenario)),
                         scenario.period).substeps


def build_plant(setup):
    """The plant of a Fig. 6 setup (``diagrams.fig6.Fig6Setup``) by ``plant.model``, named
    :data:`PLANT`: ``closed_form``, the project's :class:`~systems.five_bar_plant.FiveBarPlant`
    with its contact in the step (any lane count); ``multibody``, Drake's MultibodyPlant
    (:func:`build_multibody_robot`, one lane). Input ``tau_m``; outputs :data:`OUTPUTS`."""
    from diagrams.robot_loop import build_robot_with_contact
    S = list(setup.scenarios)
    model = S[0].plant.model
    if any(x.plant.model != model for x in S):
        raise ValueError("plant.model differs between lanes: allowed one plant model per "
                         "diagram")
    if model == "multibody":
        plant = build_multibody_robot(S, setup.q_home)
    else:
        N = len(S)
        params, contacts = list(setup.plant_params), list(setup.contacts)
        plant = build_robot_with_contact(params if N > 1 else params[0], setup.q_home,
                                         contacts if N > 1 else contacts[0], S[0].period, N,
                                         setup.motions)
    plant.set_name(PLANT)
    return plant


def plant_rest_torque(setup, plant) -> np.ndarray:
    """The motor torques that hold ``plant`` (:func:`build_plant` of ``setup``) still at the
    setup's start pose, one row (tau_1, tau_2) per lane [N m]: what the plant itself needs
    (its own gravity), which is the ``tau_rest`` its controller is started with."""
    from diagrams.robot_loop import rest_torque
    if setup.scenarios[0].plant.model == "multibody":
        return multibody_rest_torque(plant, setup.q_home)[None, :]
    return rest_torque(setup.plant_params, setup.q_home)


def multibody_params(scenario: Scenario) -> FiveBarParams:
    """The scenario's true five-bar (``plant.*``, the scales applied)."""
    return scenario.plant.five_bar_params()


def check_multibody_scenario(scenario) -> Scenario:
    """The one scenario a multibody diagram runs; ValueError (one line, naming the key) for
    what the multibody plant cannot do."""
    if isinstance(scenario, (list, tuple)):
        if len(scenario) != 1:
            raise ValueError(f"scenario is a list of {len(scenario)} scenarios (lanes = "
                             f"{len(scenario)}): allowed one scenario per multibody diagram "
                             "(plant.model = multibody runs lanes = 1)")
        scenario = scenario[0]
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario = {scenario!r} is not a diagrams.scenario.Scenario")
    s = scenario.surface
    if s.moving:
        raise ValueError(f"surface.motion = {s.motion!r} is out of range for the multibody "
                         "plant: allowed 0 (the surface at its placement; a moving surface "
                         "needs plant.model = closed_form)")
    if s.exponent != 1.0:
        raise ValueError(f"surface.exponent = {s.exponent!r} is out of range for the multibody "
                         "plant: allowed 1.0 (SAP's point contact is linear)")
    if s.hc_dissipation != 0.0:
        raise ValueError(f"surface.hc_dissipation = {s.hc_dissipation!r} is out of range for the "
                         "multibody plant: allowed 0.0 (SAP's damping is linear)")
    for i, m in enumerate(scenario.plant.link_masses):
        if not m > 0.0:
            raise ValueError(f"plant.link_masses[{i}] = {m!r} is out of range for the multibody "
                             "plant: allowed > 0 (a massless link leaves its joint without "
                             "inertia)")
    return scenario


def _selector(rows, width: int) -> np.ndarray:
    D = np.zeros((len(rows), width))
    for r, c in enumerate(rows):
        D[r, c] = 1.0
    return D


def build_multibody_robot(scenario, q0=None, compensate_implicit_spring: bool = True) -> Diagram:
    """The robot of ``scenario`` (its ``plant``, ``surface`` and ``period``) on Drake's
    MultibodyPlant (module docstring: ports, discretization). ``q0``: the default start pose
    [rad] (``Q_HOME`` if omitted), at rest. The surface is placed by
    :func:`diagrams.scenario.contact_params` from the end effector at ``Q_HOME``.
    ``compensate_implicit_spring=False`` gives the contact SAP's continuous-time mapping
    ``tau_d = c / k`` (it then damps with ``c + k T``; for comparisons only).

    The returned diagram is a plain Diagram: its MultibodyPlant is the subsystem ``plant``;
    the contact it realizes is :func:`multibody_contact` of the scenario."""
    scenario = check_multibody_scenario(scenario)
    params = multibody_params(scenario)
    T = scenario.period
    check_explicit_friction(params, T)
    x_home = forward_kinematics(params.geometry, Q_HOME)
    contact = contact_params(scenario, x_home)

    b = DiagramBuilder()
    # Sampled output ports (Drake's default, stated): the contact results at t_{k+1} are
    # those of the step [t_k, t_{k+1}], FiveBarPlant's f_env, without feedthrough.
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=T, discrete_contact_approximation="sap",
                             use_sampled_output_ports=True), b)
    Parser(plant).AddModelsFromString(model_text(params), "sdf")
    gx, gy = params.gravity
    plant.mutable_gravity_field().set_gravity_vector([gx, gy, 0.0])
    _, slide = add_environment(plant, contact, T, compensate_implicit_spring,
                                      FiveBarDynamics(params).normal_mass_bound())
    plant.Finalize()
    nq, nv = plant.num_positions(), plant.num_velocities()
    ns = nq + nv
    j1, j2, j4 = (plant.GetJointByName(n) for n in ("joint1", "joint2", "joint4"))

    torque = b.AddNamedSystem("motor_torque_and_friction", MotorTorqueAndFriction(
        params, ns, nv, (j1.velocity_start(), j2.velocity_start())))
    b.Connect(plant.get_state_output_port(), torque.state)
    b.Connect(torque.generalized_force, plant.get_applied_generalized_force_input_port())
    b.ExportInput(torque.tau_m, "tau_m")

    def gain(name, rows):
        return b.AddNamedSystem(name, MatrixGain(_selector(rows, ns)))

    sel_q = gain("select_q", (j1.position_start(), j2.position_start()))
    sel_w = gain("select_qdot", (nq + j1.velocity_start(), nq + j2.velocity_start()))
    motion = b.AddNamedSystem("end_effector_motion", EndEffectorMotion(
        params, ns, nq, j1.position_start(), j4.position_start()))
    split = b.AddNamedSystem("split_x_xdot", Demultiplexer([2, 2]))
    body = plant.GetBodyByName("link4").index()
    force = b.AddNamedSystem("environment_force", EnvironmentForce(body, contact.n))
    split_f = b.AddNamedSystem("split_f_env_normal", Demultiplexer([2, 1]))
    for sys in (sel_q, sel_w, motion):
        b.Connect(plant.get_state_output_port(), sys.get_input_port(0))
    b.Connect(motion.x_xdot, split.get_input_port(0))
    b.Connect(plant.get_contact_results_output_port(), force.contact_results)
    b.Connect(force.f_env_normal, split_f.get_input_port(0))
    if slide is not None:
        hand = gain("select_hand", (slide.position_start(), nq + slide.velocity_start()))
        b.Connect(plant.get_state_output_port(), hand.get_input_port(0))
    else:
        hand = b.AddNamedSystem("no_hand", ConstantVectorSource(np.zeros(2)))
    b.ExportOutput(sel_q.get_output_port(0), "q")
    b.ExportOutput(sel_w.get_output_port(0), "qdot")
    b.ExportOutput(split.get_output_port(0), "x")
    b.ExportOutput(split.get_output_port(1), "xdot")
    b.ExportOutput(split_f.get_output_port(0), "f_env")
    b.ExportOutput(split_f.get_output_port(1), "f_normal")
    b.ExportOutput(hand.get_output_port(0), "hand")

    q0 = np.array(Q_HOME if q0 is None else q0, dtype=float)
    _set_default_angles(plant, q0)
    return b.Build()


def multibody_contact(scenario, compensate_implicit_spring: bool = True) -> tuple:
    """``(contact, geometry)`` of :func:`build_multibody_robot` for ``scenario``: the
    ContactParams or HandParams placed from the home pose, and the
    :class:`~systems.five_bar_multibody.ContactGeometry` (stiffness, damping and SAP
    relaxation time) that realizes it."""
    scenario = check_multibody_scenario(scenario)
    params = multibody_params(scenario)
    contact = contact_params(scenario, forward_kinematics(params.geometry, Q_HOME))
    return contact, contact_geometry(contact, scenario.period, compensate_implicit_spring)


def multibody_rest_torque(diagram: Diagram, q0) -> np.ndarray:
    """The motor torques [N m] that hold the multibody robot still at ``q0`` (free of the
    surface): Drake's gravity generalized forces reduced to the motors, ``-S^T tau_g``
    (friction is zero at rest); the ``tau_rest`` a controller is initialized with."""
    plant = diagram.GetSubsystemByName("plant")
    ctx = plant.CreateDefaultContext()
    S = np.zeros((plant.num_velocities(), 2))
    for name, theta in _tree_angles(q0).items():
        joint = plant.GetJointByName(name)
        joint.set_angle(ctx, theta)
        S[joint.velocity_start()] = TREE_MAP[name]
    return -S.T @ plant.CalcGravityGeneralizedForces(ctx)


def _tree_angles(q) -> dict:
    return {name: r[0] * float(q[0]) + r[1] * float(q[1]) for name, r in TREE_MAP.items()}


def _set_default_angles(plant, q0) -> None:
    if q0.shape != (2,) or not np.all(np.isfinite(q0)):
        raise ValueError(f"q0 = {q0!r} is out of range: allowed two finite motor angles [rad]")
    for name, theta in _tree_angles(q0).items():
        plant.GetJointByName(name).set_default_angle(theta)


def set_multibody_default_state(diagram: Diagram, context, q0, qdot=(0.0, 0.0),
                                hand=(0.0, 0.0)) -> None:
    """Write the start ``q0`` [rad], ``qdot`` [rad/s] (the tree's angles and rates that
    close the loop: ``theta = S q``) and the hand's ``(y, ydot)`` [m, m/s] into
    ``context``: the root context of the diagram that holds the robot (or of the robot's
    own diagram), before the first step (``f_env`` is the plant's sampled contact results:
    empty in a new context)."""
    plant = diagram.GetSubsystemByName("plant")      # by name: a Clone() has no attributes
    pc = plant.GetMyMutableContextFromRoot(context)
    q0 = np.asarray(q0, dtype=float)
    w0 = np.asarray(qdot, dtype=float)
    if q0.shape != (2,) or w0.shape != (2,):
        raise ValueError(f"q0 = {q0!r}, qdot = {w0!r}: allowed two values each")
    for name, r in TREE_MAP.items():
        joint = plant.GetJointByName(name)
        joint.set_angle(pc, r[0] * q0[0] + r[1] * q0[1])
        joint.set_angular_rate(pc, r[0] * w0[0] + r[1] * w0[1])
    y, ydot = (float(h) for h in hand)
    if not plant.HasJointNamed(HAND_JOINT):
        if (y, ydot) != (0.0, 0.0):
            raise ValueError(f"hand = {tuple(hand)!r} is out of range: allowed (0, 0) without "
                             "a yielding hand (surface.model = spring_damper)")
    else:
        slide = plant.GetJointByName(HAND_JOINT)
        slide.set_translation(pc, y)
        slide.set_translation_rate(pc, ydot)
