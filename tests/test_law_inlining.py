"""systems.law_inlining: the generated laws compute what the laws as written compute.

Each check is an identity of floating-point arithmetic that the generator relies on (a
product with a zero coefficient adds nothing, the same operation on the same values gives
the same bits), checked on the generated code's operations and on its values; and the
plant's contact substep, generated with every rule on, against the plain RK4 step of the
law it expands, at one lane and at several."""

import ast
import math
import types

import numpy as np
import pytest

from systems import law_inlining
from systems.lanes import ARRAY_OPS, SCALAR_OPS


def law_from(source: str, **globs):
    """A law written in the test (``source`` lets the generator read it)."""
    env = dict(globs, math=math, np=np)
    exec(compile(source, "<test law>", "exec"), env)
    fn = next(v for k, v in env.items() if isinstance(v, types.FunctionType) and k == "law")
    fn.source = source
    return fn


def operations(made) -> dict:
    """Counts of the arithmetic operations and calls in a generated law's code."""
    counts = {"binop": 0, "call": 0}
    for node in ast.walk(made.definition):
        if isinstance(node, ast.BinOp):
            counts["binop"] += 1
        elif isinstance(node, ast.Call):
            counts["call"] += 1
    return counts


LINEAR = "def law(c, x, y):\n    return c.a * x + c.b * y - c.g * x * y\n"


@pytest.mark.parametrize("ops", [SCALAR_OPS, ARRAY_OPS])
def test_zero_coefficients_drop_their_terms_and_keep_the_value(ops):
    rng = np.random.default_rng(1)
    law = law_from(LINEAR)
    c = types.SimpleNamespace(a=1.7, b=0.0, g=0.0)
    made = law_inlining.inline_law(law, numbers=("x", "y"), expandable=True,
                                   drop_zeros=True, c=c)
    assert operations(made)["binop"] == 1          # a x: the b and g terms are gone
    kept = law_inlining.inline_law(law, numbers=("x", "y"), expandable=True,
                                   drop_zeros=False, c=c)
    assert operations(kept)["binop"] == 6          # as written: 4 products, 2 sums
    for _ in range(20):
        x, y = rng.normal(size=2) if ops is SCALAR_OPS else rng.normal(size=(2, 7))
        want = law(c, x, y)
        assert np.array_equal(made(c, x, y), want)  # a x + 0 y - 0 x y == a x
        assert np.array_equal(kept(c, x, y), want)


def test_a_zero_array_coefficient_drops_like_a_zero_float():
    law = law_from(LINEAR)
    c = types.SimpleNamespace(a=np.full(3, 2.0), b=np.zeros(3), g=np.array([0.0, 1.0, 0.0]))
    made = law_inlining.inline_law(law, numbers=("x", "y"), expandable=True,
                                   drop_zeros=True, c=c)
    # b is zero in every lane (dropped); g only in some (kept: a x - g x y).
    assert operations(made)["binop"] == 4
    x, y = np.array([0.3, -1.2, 2.0]), np.array([1.1, 0.4, -0.7])
    assert np.array_equal(made(c, x, y), law(c, x, y))


TRIG = ("def law(c, q, w):\n"            # as a Jacobian and Jdot qdot each take sin, cos
        "    s = c.ops.sin(q)\n"
        "    k = c.ops.cos(q)\n"
        "    s_again = c.ops.sin(q)\n"
        "    k_again = c.ops.cos(q)\n"
        "    return (s * w + c.l * s_again, k * w - c.l * k_again)\n")


@pytest.mark.parametrize("ops", [SCALAR_OPS, ARRAY_OPS])
def test_a_repeated_pure_call_is_computed_once_with_the_same_bits(ops):
    law = law_from(TRIG)
    c = types.SimpleNamespace(ops=ops, l=0.3)
    made = law_inlining.inline_law(law, numbers=("q", "w"), expandable=True, c=c)
    assert operations(made)["call"] == 2           # sin q and cos q, once each
    rng = np.random.default_rng(2)
    for _ in range(20):
        q, w = (rng.uniform(-3, 3, size=2) if ops is SCALAR_OPS
                else rng.uniform(-3, 3, size=(2, 5)))
        got, want = made(c, q, w), law(c, q, w)
        assert all(np.array_equal(a, b) for a, b in zip(got, want))


def test_values_a_law_returns_are_not_shared():
    # Returned arrays may be written into by the caller (the plant's substep loop writes
    # its lanes into the state it gets back): two returned equal expressions stay two.
    law = law_from("def law(c, q):\n    a = c.ops.sin(q)\n    b = c.ops.sin(q)\n"
                   "    return a, b\n")
    c = types.SimpleNamespace(ops=ARRAY_OPS)
    made = law_inlining.inline_law(law, numbers=("q",), expandable=True, c=c)
    a, b = made(c, np.linspace(0.0, 1.0, 4))
    assert a is not b and np.array_equal(a, b)


def test_generated_laws_are_reused_only_for_equal_constants():
    law = law_from(LINEAR)
    one = law_inlining.inline_law(law, numbers=("x", "y"), c=types.SimpleNamespace(
        a=1.0, b=2.0, g=0.5))
    again = law_inlining.inline_law(law, numbers=("x", "y"), c=types.SimpleNamespace(
        a=1.0, b=2.0, g=0.5))
    assert again is one
    for other in ({"a": 1.0, "b": 2.0, "g": 0.25}, {"a": 1.0, "b": -0.0, "g": 0.5},
                  {"a": np.ones(2), "b": 2.0, "g": 0.5}):
        made = law_inlining.inline_law(law, numbers=("x", "y"),
                                       c=types.SimpleNamespace(**other))
        assert made is not one
        x, y = 0.7, -0.2
        assert np.array_equal(made(types.SimpleNamespace(**other), x, y),
                              law(types.SimpleNamespace(**other), x, y))
    # The sign of a zero is a different constant: 1/-0.0 and 1/0.0 differ.
    div = law_from("def law(c, x):\n    return x / c.z\n")
    pos = law_inlining.inline_law(div, numbers=("x",), c=types.SimpleNamespace(z=0.0))
    neg = law_inlining.inline_law(div, numbers=("x",), c=types.SimpleNamespace(z=-0.0))
    with np.errstate(divide="ignore"):
        assert pos(None, np.array([1.0]))[0] == math.inf
        assert neg(None, np.array([1.0]))[0] == -math.inf


@pytest.mark.parametrize("lanes", [1, 4])
def test_contact_substep_equals_the_plain_rk4_step_of_its_law(lanes):
    """The plant's generated contact substep (every rule on: zero terms dropped, the
    external force bound to zero, repeated calls shared) against ``rk4_step`` of
    ``surface_derivative`` as written, from states in and out of contact."""
    from systems.five_bar_contact import surface_derivative
    from systems.five_bar_dynamics import rk4_step
    from systems.five_bar_plant import FiveBarPlant
    from systems.compliant_contact import ContactParams

    contact = ContactParams(p0=(0.06, 0.15), n=(-1.0, 0.0), stiffness=3e4, damping=20.0)
    plant = FiveBarPlant(contact=contact if lanes == 1 else [contact] * lanes, lanes=lanes)
    p = plant.p
    ops = p.ops
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.normal([0.9, 2.2], 0.3, size=(lanes, 2)).T
        w = rng.normal(0.0, 1.0, size=(2, lanes))
        t = rng.normal(0.0, 0.5, size=(2, lanes))
        parts = [v[:, 0].tolist() if lanes == 1 else list(v) for v in (q, w, t)]
        (q1, q2), (w1, w2), (t1, t2) = parts
        state = (q1, q2, w1, w2, 0.0)
        got = p.substep(surface_derivative, state, p.h, p.arm, p.surface, ops, t1, t2,
                        0.0, 0.0)
        want = rk4_step(surface_derivative, state, p.h, p.arm, p.surface, ops, t1, t2,
                        0.0, 0.0)
        assert all(np.array_equal(a, b) for a, b in zip(got, want))
