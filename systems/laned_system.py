"""The laned LeafSystem base: one place for ports by component count, per-lane parameters,
reads, writes, divergence checks, the N = 1 fast path and cloning.

A block of this project is its equations, its ports and its state. It subclasses
:class:`LanedSystem`, is made a Drake system by :func:`laned_system` (a class decorator),
and in its ``_construct`` (the constructor's body, as in Drake's ``TemplateSystem`` idiom) declares

* parameters: ``self.declare_parameters(g=(value, check), ...)`` -- each a scalar (every
  lane) or one value per lane, validated once (an error names the parameter, the lane, the
  value and the allowed range) and kept as a read-only length-N array in
  ``self.parameters`` (the same type at every N);
* ports and state by component count ``k`` (a port of ``k`` components carries ``k N``
  entries, component-major: ``[c0 lane0..laneN-1, c1 lane0..laneN-1, ...]``, see
  :mod:`systems.lanes`): ``declare_input``, ``declare_state``, ``declare_state_output``;
* its laws: ``declare_output(name, k, law, inputs=..., states=...)`` and
  ``declare_update(law, inputs=..., states=..., writes=...)``. A law is a plain function
  ``law(p, [t,] *args)`` of the block's module: ``p`` the parameters, ``args`` one sequence
  of components per listed input and state (in the listed order); it returns the output's
  ``k`` components, or for an update one sequence of new components per written group (a
  group it leaves unchanged: ``None``).
* as needed: ``declare_parameter`` (one parameter whose errors carry a label, e.g. a
  pair's ``J_m[0]``), ``declare_constant`` (derived values and objects the laws use),
  ``declare_optional_input`` (the law sees ``None`` when unconnected),
  ``declare_initialization_update`` (state set at ``Simulator.Initialize``), an update's
  ``guard`` (ends the update before anything else is read), ``components`` /
  ``set_group`` / ``initial_vector`` for set-up helpers such as ``set_initial_estimate``.

What the base does with them, once for every block:

* Floats, any N: each law is generated once for the block's constants from its source
  (:func:`systems.law_inlining.inline_law`: calls to other laws expanded, ``p``'s floats as
  literals and its arrays as globals, branches on constants decided, a repeated pure call
  such as ``sin q1`` computed once; the same arithmetic: the same results bit for bit),
  since at one lane the calls of a law made of small functions cost more than its
  arithmetic, and at N lanes each array operation saved is one numpy call saved.

* N = 1 (float): every value a law sees is a Python float (``p`` holds floats; a port is
  read with ``tolist()``; results are written element by element), the cheapest pydrake
  path -- a numpy call on a 2-vector costs about 1 us here, a float operation 0.05 us.
  N > 1: ``p`` holds the length-N arrays and a port's components are the rows of its
  ``(k, N)`` view, so the same law runs element-wise (branches with ``ops.where``,
  :mod:`systems.lanes`). AutoDiffXd and Expression: values are those scalars (N = 1) or
  object arrays of them (N > 1: Drake's ``Clone()`` of a float system goes through
  AutoDiffXd and back, so a laned block must convert too).
* Divergence: inputs and state groups declared with ``check=True`` are tested at every
  update with one comparison; when it fails, :class:`~systems.validation.DivergenceError`
  names the block, the signal, the time and the lane.
* State lives in the Context: a block keeps nothing it changes after construction, so one
  built diagram runs in several contexts at once, and ``Clone()`` / scalar conversion
  rebuild a block from the arguments it was constructed with (the decorator makes it a
  ``TemplateSystem`` of ``float``, ``AutoDiffXd`` and ``Expression``).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from pydrake.systems.framework import DiscreteStateIndex, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from systems.lanes import count, ops_for
from systems.law_inlining import inline_law
from systems.validation import DivergenceError

DIVERGENCE_BOUND = 1e12
"""A value beyond this magnitude (or NaN) counts as diverged (the rule of
:func:`systems.validation.check_finite`)."""


def lane_array(name: str, value, check, lanes: int) -> np.ndarray:
    """A parameter as a read-only float array of one value per lane: a scalar ``value`` is
    ``check(name, value)`` for every lane, a sequence of ``lanes`` entries is checked lane
    by lane (``check(f"{name}[lane {i}]", x)``)."""
    if np.ndim(value) == 0:
        vals = [check(name, value)] * lanes
    else:
        seq = list(value) if isinstance(value, (list, tuple)) else \
            list(np.asarray(value, dtype=object).reshape(-1))
        if len(seq) != lanes:
            raise ValueError(f"{name} has {len(seq)} entries: allowed a scalar or one entry "
                             f"per lane (lanes = {lanes})")
        vals = [check(f"{name}[lane {i}]", x) for i, x in enumerate(seq)]
    arr = np.array(vals, dtype=float)
    arr.setflags(write=False)
    return arr


def _first_bad(values) -> tuple:
    """``(component, lane, value)`` of the first entry that is NaN or beyond the bound."""
    for i, c in enumerate(values):
        a = np.asarray(c, dtype=float).reshape(-1)
        bad = ~(np.abs(a) <= DIVERGENCE_BOUND)
        if bad.any():
            j = int(np.flatnonzero(bad)[0])
            return i, j, a[j].item()
    return None


class LanedSystem:
    """The base of every laned block (a mixin of ``LeafSystem_[T]``, joined by
    :func:`laned_system`). Subclasses implement ``_construct(self, ...)`` (the constructor's
    arguments but ``lanes``); see the module docstring.

    After construction: ``lanes`` (N), ``ops`` (:data:`systems.lanes.SCALAR_OPS` at N = 1,
    ``ARRAY_OPS`` at N > 1), ``parameters`` (read-only length-N arrays), ``period``."""


    # -- construction --------------------------------------------------------------------
    def declare_parameters(self, **specs) -> None:
        """``name=(value, check)``: each kept as a read-only length-N array in
        ``self.parameters`` and, for the laws, as a float (N = 1) or the array (N > 1)."""
        N = self.lanes
        for name, (value, check) in specs.items():
            arr = lane_array(name, value, check, N)
            setattr(self.parameters, name, arr)
            setattr(self._p, name, float(arr[0]) if N == 1 else arr)

    def declare_parameter(self, name: str, value, check, label: str | None = None) -> None:
        """One parameter, as :meth:`declare_parameters` declares it, whose errors name
        ``label`` instead of ``name`` (e.g. ``J_m[0]`` for the first entry of a pair kept
        as ``J_m0``)."""
        arr = lane_array(name if label is None else label, value, check, self.lanes)
        setattr(self.parameters, name, arr)
        setattr(self._p, name, float(arr[0]) if self.lanes == 1 else arr)

    def declare_constant(self, name: str, value) -> None:
        """A value the laws need that is derived from the parameters at construction (a
        filter coefficient, say): a float or length-N array, or any constant object."""
        setattr(self._p, name, value)

    @property
    def p(self):
        """The parameters and constants as the laws see them (floats at N = 1)."""
        return self._p

    def declare_input(self, name: str, k: int, check: bool = False):
        """An input port of ``k`` components (``k N`` entries); ``check``: test it for
        divergence at every update."""
        port = self.DeclareVectorInputPort(name, k * self.lanes)
        if check:
            self._checked.append((name, port))
        return port

    def declare_optional_input(self, name: str, k: int):
        """An input port of ``k`` components that may be left unconnected: a law then sees
        ``None`` for it (one ``HasValue`` test per read)."""
        port = self.DeclareVectorInputPort(name, k * self.lanes)
        self._optional.add(int(port.get_index()))
        return port

    def declare_state(self, name: str, k: int, initial=0.0, check: bool = False,
                      finite: bool = True) -> int:
        """A discrete-state group of ``k`` components; ``initial`` a scalar, ``k`` values
        (every lane) or ``k N`` component-major values (``finite=False``: NaN and infinities
        allowed, e.g. "not yet" markers). Returns the group index."""
        vec = (np.full(k * self.lanes, float(initial)) if np.ndim(initial) == 0 else
               self.initial_vector(name, initial, k, finite))
        group = int(self.DeclareDiscreteState(vec))
        # Construction-time tables (indexed by group: Drake numbers groups from 0).
        self._state_k.append(k)
        self._state_names.append(name)
        if check:
            self._checked_groups.add(group)
        return group

    def initial_vector(self, name: str, value, k: int, finite: bool = True) -> np.ndarray:
        """``value`` (``k`` values for every lane, or ``k N`` component-major values) as the
        flat ``k N`` vector of a group; ValueError naming ``name``."""
        N = self.lanes
        try:
            a = np.asarray(value, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError(f"{name} = {value!r} is not a vector of numbers") from None
        if a.size == k:
            a = np.repeat(a, N)
        if a.size != k * N or (finite and not np.all(np.isfinite(a))):
            sizes = f"{k}" if N == 1 else f"{k} (every lane) or {k * N}"
            raise ValueError(f"{name} = {value!r} is out of range: allowed {sizes} finite "
                             "entries")
        return a

    def components(self, name: str, value, k: int):
        """``value`` (``k`` values for every lane, or ``k N`` component-major values) as the
        ``k`` components a law sees: floats at N = 1, the rows of the ``(k, N)`` array at
        N > 1 (for set-up helpers that call a block's laws); ValueError naming ``name``."""
        a = self.initial_vector(name, value, k)
        return a.tolist() if self.lanes == 1 else list(a.reshape(k, self.lanes))

    def declare_state_output(self, name: str, group: int):
        """An output port that is a state group (no callback, no feedthrough)."""
        return self.DeclareStateOutputPort(name, DiscreteStateIndex(int(group)))

    def _tickets(self, inputs, states, time):
        t = {self.input_port_ticket(p.get_index()) for p in inputs}
        t |= {self.discrete_state_ticket(DiscreteStateIndex(int(g))) for g in states}
        if time:
            t.add(self.time_ticket())
        return t or {self.nothing_ticket()}

    def declare_output(self, name: str, k: int, law, inputs=(), states=(), time=False):
        """An output port of ``k`` components computed by ``law(p, [t,] *inputs, *states)``
        (which returns its ``k`` components); its prerequisites are exactly the listed
        inputs and states (and the time, with ``time=True``)."""
        env = {"law": law, "p": self._p}
        self._law_envs.append((env, self._numbers(inputs, states, time), ()))
        args = self._read_args(env, inputs, states, time)
        src = (f"def calc(context, output):\n"
               f"    r = law(p, {args})\n" + self._write_src("output.get_mutable_value()",
                                                            "output", k, "r", "    "))
        return self.DeclareVectorOutputPort(name, k * self.lanes, _compiled(src, env, "calc"),
                                            self._tickets(inputs, states, time))

    def declare_update(self, law, inputs=(), states=(), writes=(), time=False,
                       outputs=(), guard=None, guard_states=()) -> None:
        """The periodic discrete update at ``self.period``: ``law(p, [t,] *inputs, *outputs,
        *states)`` returns the new components of the group in ``writes`` (one group), or
        one sequence per group in ``writes`` (several; None leaves a group as it is).
        ``outputs``: this block's own output ports to read (from the cache: the value
        computed at this sample). Inputs declared with ``check=True`` are tested for
        divergence before the law, the written groups declared with ``check=True`` after.
        ``guard(p, [t,] *guard_states)``: when it returns False the update ends there,
        nothing else read or written (for a block whose state can no longer change, e.g. a
        phase that is final in every lane: the guard reads only what it needs)."""
        self.DeclarePeriodicDiscreteUpdateEvent(
            self.period, 0.0, self._update_callback(law, inputs, states, writes, time, outputs,
                                                    guard, guard_states))

    def declare_initialization_update(self, law, inputs=(), states=(), writes=(),
                                      time=False) -> None:
        """A discrete update at initialization (``Simulator.Initialize``), written as for
        :meth:`declare_update`: e.g. state sampled from a function of the start time."""
        self.DeclareInitializationDiscreteUpdateEvent(
            self._update_callback(law, inputs, states, writes, time, (), once=True))

    def _update_callback(self, law, inputs, states, writes, time, outputs, guard=None,
                         guard_states=(), once=False):
        env = {"law": law, "p": self._p, "check": self._check, "guard": guard,
               "BOUND": DIVERGENCE_BOUND, "ABS": np.abs, "ALL": np.all}
        read_ports = tuple(inputs) + tuple(outputs)
        if not once:                       # a law run once is not worth generating
            self._law_envs.append((env, self._numbers(read_ports, states, time),
                                   self._numbers((), guard_states, time)))
        # N = 1 floats: a checked input is read once (a list) and tested with one inline
        # comparison; the check (which finds the signal) is called only when it fails.
        # Lanes: one comparison on the port's vector.
        fast = self._float and self.lanes == 1
        local = {}
        lines = ["def update(context, discrete_state):"]
        for i, (signal, port) in enumerate(self._checked):
            env[f"c{i}"] = port.Eval
            env[f"s{i}"] = signal
            if fast:
                lines.append(f"    v{i} = c{i}(context).tolist()")
                lines.append(f"    if not {_abs_sum(f'v{i}', port.size())} <= BOUND:")
                lines.append(f"        check(context, s{i}, v{i})")
                for j, q in enumerate(read_ports):
                    if q is port:
                        local[j] = f"v{i}"
            elif self._float:
                lines.append(f"    v{i} = c{i}(context)")
                lines.append(f"    if not (ABS(v{i}) <= BOUND).all():")
                lines.append(f"        check(context, s{i}, v{i})")
            else:
                lines.append(f"    check(context, s{i}, c{i}(context))")
        args = self._read_args(env, read_ports, states, time, update=True, local=local)
        fetched = list(dict.fromkeys(int(g) for g in guard_states))
        if guard is not None:
            if self._float:
                for g in fetched:
                    lines.append(f"    d{g} = discrete_state.get_mutable_value({g})")
            guard_args = self._read_args(env, (), guard_states, time, update=True)
            lines.append(f"    if not guard(p, {guard_args}):\n        return")
        read = list(dict.fromkeys(int(g) for g in states))
        if self._float:                    # the groups read: fetched once, before the law
            for g in read:
                if g not in fetched:
                    lines.append(f"    d{g} = discrete_state.get_mutable_value({g})")
        lines.append(f"    r = law(p, {args})")
        several = len(writes) > 1
        for j, g in enumerate(writes):
            g = int(g)
            value, ind = (f"r[{j}]", "        ") if several else ("r", "    ")
            if several:
                lines.append(f"    if {value} is not None:")
            if g in self._checked_groups:
                env[f"w{j}"] = self._state_names[g]
                k = self._state_k[g]
                if fast:
                    lines.append(f"{ind}if not {_abs_sum(value, k)} <= BOUND:")
                    lines.append(f"{ind}    check(context, w{j}, {value})")
                elif self._float:          # lanes: components are arrays (or scalars)
                    lines.append(f"{ind}if not ALL({_abs_sum(value, k)} <= BOUND):")
                    lines.append(f"{ind}    check(context, w{j}, {value})")
                else:
                    lines.append(f"{ind}check(context, w{j}, {value})")
            if self._float and g not in read and g not in fetched:   # only written: fetched here
                lines.append(f"{ind}d{g} = discrete_state.get_mutable_value({g})")
            target = f"d{g}" if self._float else f"discrete_state.get_mutable_vector({g})"
            lines.append(self._write_src(target, target, self._state_k[g], value, ind))
        src = "\n".join(lines) + "\n"
        return _compiled(src, env, "update")

    def _inline_laws(self) -> None:
        """Floats, once the block is declared: each callback's law (and guard) replaced by
        the law generated for this block's constants (:func:`systems.law_inlining.
        inline_law`: the calls to other laws expanded, ``p``'s floats as literals, branches
        on constants decided, repeated pure calls shared; the same arithmetic, so the same
        results bit for bit). At one lane a Python call costs about 0.1-0.2 us and an
        attribute read 0.02 us, a float operation 0.02-0.05 us: in a law of small functions
        the calls cost more than the arithmetic; at N lanes a numpy call costs about 1 us
        whatever N up to hundreds, so each one shared is saved."""
        for env, *numbers in self._law_envs:
            for key, passed in zip(("law", "guard"), numbers):
                law = env.get(key)
                if law is not None and law.__code__.co_argcount >= 1:
                    names = law.__code__.co_varnames[:law.__code__.co_argcount]
                    env[key] = inline_law(law, numbers=[names[i + 1] for i in passed
                                                        if i + 1 < len(names)],
                                          **{names[0]: self._p})

    def _numbers(self, ports, states, time) -> list:
        """The positions (after ``p``) of a law's arguments that are numbers or lists of
        them: the time, the ports' and the states' values, but an optional input's (None
        when unconnected)."""
        n = int(bool(time))
        optional = {n + i for i, port in enumerate(ports)
                    if int(port.get_index()) in self._optional and hasattr(port, "HasValue")}
        return [i for i in range(n + len(ports) + len(states)) if i not in optional]

    def _check(self, context, signal, values) -> None:
        """Raise :class:`DivergenceError` if a value is NaN or beyond the bound (one
        comparison on the hot path; the search for the lane only when it fails)."""
        if not self._float:                # AutoDiffXd / Expression: not checked
            return
        if self.lanes == 1:
            if sum(map(abs, values)) <= DIVERGENCE_BOUND:
                return
        elif np.all(np.abs(values) <= DIVERGENCE_BOUND):
            return
        if self.lanes > 1 and isinstance(values, np.ndarray):
            values = values.reshape(-1, self.lanes)        # a flat port: its components
        bad = _first_bad(values)
        if bad is not None:
            raise DivergenceError(self.get_name() or self.block_name, signal,
                                  context.get_time(), bad[2],
                                  bad[1] if self.lanes > 1 else None)

    # -- the fast path: each callback is one generated function ----------------------------
    # A Python frame costs about 0.1-0.2 us and a pydrake callback 5 us, so every read and
    # write is inlined into the callback's source: N = 1 floats read with tolist() and
    # written element by element, N > 1 rows of (k, N) views, other scalars through
    # CopyToVector / SetAtIndex.
    def _read_args(self, env, inputs, states, time, update=False, local=None) -> str:
        N, args = self.lanes, ["context.get_time()"] if time else []
        optional = self._optional
        for i, port in enumerate(inputs):
            if local and i in local:       # already read into a local (a checked input)
                args.append(local[i])
                continue
            env[f"e{i}"] = port.Eval
            k = port.size() // N
            read = (f"e{i}(context).tolist()" if N == 1 else
                    f"(e{i}(context),)" if k == 1 else      # one component: the array
                    f"e{i}(context).reshape({k}, {N})")
            if int(port.get_index()) in optional and hasattr(port, "HasValue"):  # an input
                env[f"h{i}"] = port.HasValue
                read = f"({read} if h{i}(context) else None)"
            args.append(read)
        for g in states:
            g = int(g)
            k = self._state_k[g]
            # An update reads its state from discrete_state (which holds it on entry:
            # 0.6 us against 1.3 us for the context's); N > 1 copies, so that no written
            # group aliases a value read.
            if not self._float:
                vec = (f"discrete_state.get_mutable_vector({g})" if update else
                       f"context.get_discrete_state({g})")
                args.append(f"{vec}.CopyToVector()" +
                            (".tolist()" if N == 1 else f".reshape({k}, {N})"))
            elif update:                   # d{g}: the group's array, fetched once
                args.append(f"d{g}.tolist()" if N == 1 else f"(d{g}.copy(),)" if k == 1 else
                            f"d{g}.reshape({k}, {N}).copy()")
            else:
                value = f"context.get_discrete_state({g}).get_value()"
                args.append(f"{value}.tolist()" if N == 1 else f"({value},)" if k == 1 else
                            f"{value}.reshape({k}, {N})")
        return ", ".join(args)

    def _write_src(self, array, vector, k, value, ind) -> str:
        N = self.lanes
        if not self._float:
            if N == 1:
                return (f"{ind}v = {vector}\n{ind}for i, c in enumerate({value}):\n"
                        f"{ind}    v.SetAtIndex(i, c)")
            return (f"{ind}v = {vector}\n{ind}for i, c in enumerate({value}):\n"
                    f"{ind}    for j, x in enumerate(np.broadcast_to(np.asarray(c, dtype=object),"
                    f" ({N},))):\n{ind}        v.SetAtIndex(i * {N} + j, x)")
        if N > 1:
            if k == 1:
                return f"{ind}{array}[:] = {value}[0]"
            if k <= 4:
                return f"{ind}a = {array}.reshape({k}, {N})\n{ind}r_ = {value}\n" + "".join(
                    f"{ind}a[{i}] = r_[{i}]\n" for i in range(k)).rstrip("\n")
            return (f"{ind}a = {array}.reshape({k}, {N})\n"
                    f"{ind}for i, c in enumerate({value}):\n{ind}    a[i] = c")
        if k == 1:
            return f"{ind}{array}[0] = {value}[0]"
        if k <= 4:
            return f"{ind}a = {array}\n{ind}" + ", ".join(f"a[{i}]" for i in range(k)) + \
                f" = {value}"
        return f"{ind}{array}[:] = {value}"

    # -- per-context helpers ---------------------------------------------------------------
    def set_group(self, context, group: int, value) -> None:
        """Set a state group in ``context`` (this block's own) from ``k`` values (every
        lane) or ``k N`` component-major values."""
        vec = self.initial_vector(self._state_names[group], value, self._state_k[group])
        context.SetDiscreteState(group, vec)

    def lane(self, flat, i: int) -> np.ndarray:
        """Lane ``i``'s components from a flat component-major vector (a logged port)."""
        return np.asarray(flat).reshape(-1, self.lanes)[:, i]


def _abs_sum(name: str, k: int) -> str:
    """Source of ``abs(name[0]) + ... + abs(name[k-1])`` (NaN makes it fail ``<=``)."""
    return "(" + " + ".join(f"abs({name}[{i}])" for i in range(k)) + ")"


def _compiled(source: str, env: dict, name: str):
    env.setdefault("np", np)
    exec(compile(source, f"<laned {name}>", "exec"), env)
    return env[name]


def laned_system(cls):
    """Make a :class:`LanedSystem` subclass a Drake system: a ``TemplateSystem`` whose
    ``float`` instantiation is returned (so ``Block(...)`` builds the float system and
    ``Block_[AutoDiffXd]`` exists for analysis). The instance's constructor arguments are
    its only configuration: scalar conversion and ``Clone()`` call the constructor again
    with them."""
    name = cls.__name__

    @TemplateSystem.define(name + "_", T_list=None)
    def template(T):
        class Impl(cls, LeafSystem_[T]):
            def _construct(self, *args, converter=None, **kwargs):
                LeafSystem_[T].__init__(self, converter)
                kwargs = dict(kwargs)
                self._ctor = (tuple(args), dict(kwargs))      # what Clone() rebuilds from
                self.lanes = N = count(kwargs.pop("lanes", 1))
                self.scalar_type = T
                self._float = T is float
                self.ops = ops_for(N)
                self.parameters = SimpleNamespace()
                self._p = SimpleNamespace()
                self._checked = []            # (name, port) of the inputs checked per update
                self._checked_groups = set()  # the state groups whose new values are checked
                self._state_k, self._state_names, self._optional = [], [], set()
                self._law_envs = []           # the callbacks' globals (their laws)
                cls._construct(self, *args, **kwargs)     # the block's declarations
                if self._float:
                    self._inline_laws()

            def _construct_copy(self, other, converter=None):
                args, kwargs = other._ctor
                Impl._construct(self, *args, converter=converter, **kwargs)

        Impl.__doc__ = cls.__doc__
        Impl.block_name = name             # for messages: "MotorPlant", not the template's
        return Impl

    default = template[None]
    default.template = template
    # Drawn and printed as the block's module and name ("systems.motor_plant.MotorPlant"),
    # not as this module's template instantiation.
    default.__module__, default.__qualname__ = cls.__module__, name
    return default
