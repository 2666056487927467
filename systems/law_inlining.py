"""Fused stage functions generated from the laws as written: :func:`inline_law`.

A law of this project is written once, as plain functions that call one another (the
plant's contact stage calls the kinematics, the gap, the contact force and the equation of
motion, :mod:`systems.five_bar_contact`). At N = 1 every such call costs a Python frame and
a tuple (0.1-0.3 us each, against 0.02-0.05 us per float operation), and every read of a
coefficient an attribute lookup: the calls cost more than the arithmetic. ``inline_law``
builds, at construction, one function from the law's own source: the calls to other laws
are expanded in place (recursively), the arguments that are constants of the block (the
coefficients, the surface, ``ops``) are bound, so that their attributes become literals
(floats) or globals (arrays, functions), branches on them are decided once (``if
s.linear``, ``J is None``), and tuples that are only unpacked or indexed are never built.

The generated function has the law's signature and computes the same operations in the
same order (every expression is the law's, only the names change), so its results are the
law's bit for bit; it is valid only for the bound constants (the caller passes them still,
unused). What cannot be expanded (a function with loops, ``try``, ``raise``, comprehensions,
``*args`` or nested functions; anything not in a ``systems`` module) stays a call: a check
is written as a one-line test that calls its error (``singularity.check_determinant``).

Two more rules, each exact: a pure call or expression repeated on the same names (``sin
q1`` for the Jacobian and again for ``Jdot qdot``) is computed once
(:func:`systems.law_passes.common_subexpressions`); and, for the plant's RK4 steps
(``drop_zeros``), the terms of a coefficient that is zero in every lane are dropped (a
zero force component, a zero external force): ``x * 0 + a`` is ``a`` but for the sign of
a zero. A law generated for equal constants is reused (``_MADE``), so building the same
diagram again costs little. At N lanes the same rules save numpy calls (about 1 us each at
hundreds of lanes, whatever N), which is what a laned step costs.
"""

from __future__ import annotations

import ast
import collections
import copy
import functools
import inspect
import itertools
import linecache
import textwrap
import types

import numpy as np

from systems.law_passes import (BINARY, COMPARE, UNARY, Unkeyed, common_subexpressions,
                                 constants_key, drop_dead)


class _Unsupported(Exception):
    """A law the generator cannot expand (it stays a call)."""


def _inlinable(fn) -> bool:
    """A plain function of a ``systems`` module (or generated with its ``source``)."""
    return (isinstance(fn, types.FunctionType)
            and ((fn.__module__ or "").startswith("systems.") or hasattr(fn, "source")
                 or hasattr(fn, "definition"))
            and fn.__code__.co_flags & (inspect.CO_VARARGS | inspect.CO_VARKEYWORDS) == 0)


@functools.lru_cache(maxsize=None)
def _definition(fn) -> ast.FunctionDef:
    """The parsed definition of ``fn`` (shared: never modified)."""
    if hasattr(fn, "definition"):
        return fn.definition
    src = getattr(fn, "source", None)
    if src is None:                        # the function's lines (inspect.getsource's
        code = fn.__code__                 # module search costs milliseconds)
        lines = linecache.getlines(code.co_filename)
        if not lines:
            raise OSError(f"no source for {fn.__qualname__}")
        src = "".join(inspect.getblock(lines[code.co_firstlineno - 1:]))
    tree = ast.parse(textwrap.dedent(src))
    node = tree.body[0]
    for sub in ast.walk(node):
        if sub is not node and isinstance(sub, (ast.For, ast.While, ast.Try, ast.With,
                                                ast.FunctionDef, ast.Lambda, ast.ListComp,
                                                ast.GeneratorExp, ast.DictComp, ast.SetComp,
                                                ast.Global, ast.Nonlocal, ast.Yield,
                                                ast.AugAssign)):
            raise _Unsupported(type(sub).__name__)
    return node


class _Builder:
    """Expands one law into straight statements (see the module docstring)."""

    def __init__(self, numbers, drop_zeros=False):
        self.drop_zeros = drop_zeros
        self.env: dict = {}
        self.globals: dict = {}         # id of a constant -> its name in env
        self.fresh = itertools.count()
        self.sequences = set(numbers)   # parameters that are numbers or sequences of numbers
        self.notnone = set(numbers)     # names whose value is never None
        self.single: set = set()        # generated names assigned exactly once

    def constant(self, value) -> ast.expr:
        """A literal for a Python float, int, bool or None (exactly those types: a numpy
        float stays a global, so that the arithmetic keeps its types), else a global."""
        if type(value) in (float, int, bool, type(None)):
            return ast.Constant(value)
        if type(value) is tuple and all(type(v) in (float, int, bool, type(None))
                                        for v in value):
            return ast.Tuple([ast.Constant(v) for v in value], ast.Load())
        name = self.globals.get(id(value))      # one name per object (so that a repeated
        if name is None:                        # call of it is seen as one)
            name = self.globals[id(value)] = f"_k{next(self.fresh)}"
            self.env[name] = value
        return ast.Name(name, ast.Load())

    def const_value(self, node, scope):
        """The Python value of ``node`` if the construction fixes it, else ``_NO``."""
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.Name):
            got = scope.get(node.id)
            if isinstance(got, _Const):
                return got.value
            if isinstance(got, ast.Constant):
                return got.value
            if isinstance(got, ast.Name) and got.id in self.env:
                return self.env[got.id]
            return _NO
        if isinstance(node, ast.Attribute):
            base = self.const_value(node.value, scope)
            if base is _NO or not hasattr(base, node.attr):
                return _NO
            return getattr(base, node.attr)
        return _NO

    # -- expressions -----------------------------------------------------------------------
    def expr(self, node, scope, out, globs):
        """``node`` rewritten for ``scope`` (statements it needs appended to ``out``)."""
        value = self.const_value(node, scope) if isinstance(
            node, (ast.Name, ast.Attribute)) else _NO
        if value is not _NO:
            return self.constant(value)
        if isinstance(node, ast.Name):
            got = scope.get(node.id)
            if isinstance(got, _Tuple):
                return _expression(got)
            if got is None:
                if node.id in globs:
                    return self.constant(globs[node.id])
                return node
            return got
        if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name) and \
                isinstance(scope.get(node.value.id), _Tuple) and \
                isinstance(node.slice, ast.Constant) and isinstance(node.slice.value, int):
            return scope[node.value.id].items[node.slice.value]
        if isinstance(node, ast.Compare) and len(node.ops) == 1 and \
                isinstance(node.ops[0], (ast.Is, ast.IsNot)) and \
                isinstance(node.comparators[0], ast.Constant) and \
                node.comparators[0].value is None:
            known = self.is_none(node.left, scope)
            if known is not None:
                return ast.Constant(known if isinstance(node.ops[0], ast.Is) else not known)
        if isinstance(node, ast.IfExp):
            test = self.expr(node.test, scope, out, globs)
            if isinstance(test, ast.Constant):
                return self.expr(node.body if test.value else node.orelse, scope, out, globs)
            then, other = [], []
            a = self.expr(node.body, scope, then, globs)
            b = self.expr(node.orelse, scope, other, globs)
            if not then and not other:
                return ast.IfExp(test, a, b)
            name = self.name("_c")             # a branch that needs statements: an if
            then.append(ast.Assign([ast.Name(name, ast.Store())], a))
            other.append(ast.Assign([ast.Name(name, ast.Store())], b))
            out.append(ast.If(test, then, other))
            return ast.Name(name, ast.Load())
        if isinstance(node, ast.BoolOp):       # short-circuit: no statements inside
            values = []
            for x in node.values:
                inner = []
                values.append(self.expr(x, scope, inner, globs))
                if inner:
                    raise _Unsupported("a call expanded inside and/or")
            return self.fold(ast.BoolOp(node.op, values))
        if isinstance(node, ast.Call):
            fn = self.const_value(node.func, scope)
            if fn is _NO and isinstance(node.func, ast.Name) and node.func.id in globs \
                    and node.func.id not in scope:
                fn = globs[node.func.id]
            elif fn is _NO and isinstance(node.func, ast.Attribute) and \
                    isinstance(node.func.value, ast.Name) and node.func.value.id in globs \
                    and node.func.value.id not in scope:      # module.law(...)
                fn = getattr(globs[node.func.value.id], node.func.attr, _NO)
            if fn is not _NO and _inlinable(fn):
                try:
                    return self.inline(fn, node, scope, out, globs)
                except _Unsupported:
                    pass
        node = copy.copy(node)
        for field, old in ast.iter_fields(node):
            if isinstance(old, ast.AST) and not isinstance(old, (ast.expr_context, ast.operator,
                                                                  ast.unaryop, ast.cmpop,
                                                                  ast.boolop)):
                setattr(node, field, self.expr(old, scope, out, globs))
            elif isinstance(old, list):
                setattr(node, field, [self.expr(x, scope, out, globs)
                                      if isinstance(x, ast.expr) else
                                      self.keyword(x, scope, out, globs)
                                      if isinstance(x, ast.keyword) else x for x in old])
        return self.without_zeros(self.fold(node))

    def fold(self, node):
        """A test or an operation on constants only, evaluated now (``p.lanes > 1``, ``arm is
        p.arm``, ``not s.linear``): a literal (Python evaluates it as the law would)."""
        if isinstance(node, ast.BoolOp):
            if not isinstance(node.values[0], ast.Constant):
                return node
            first = node.values[0].value    # a leading constant decides or drops out
            if bool(first) == isinstance(node.op, ast.Or) or len(node.values) == 1:
                return ast.Constant(first) if type(first) in (bool, int, float) else node
            rest = node.values[1:]
            return rest[0] if len(rest) == 1 else self.fold(ast.BoolOp(node.op, rest))
        if isinstance(node, ast.UnaryOp):
            parts = [node.operand]
        elif isinstance(node, ast.BinOp):
            parts = [node.left, node.right]
        elif isinstance(node, ast.Compare) and len(node.ops) == 1:
            parts = [node.left, node.comparators[0]]
        else:
            return node
        values = []
        for x in parts:
            if isinstance(x, ast.Constant):
                values.append(x.value)
            elif isinstance(x, ast.Name) and x.id in self.env:
                values.append(self.env[x.id])
            else:
                return node
        try:
            if isinstance(node, ast.UnaryOp):
                value = UNARY[type(node.op)](values[0])
            elif isinstance(node, ast.BinOp):
                value = BINARY[type(node.op)](*values)
            else:
                value = COMPARE[type(node.ops[0])](*values)
        except Exception:                  # an operator not listed, or one that raises
            return node
        if type(value) in (bool, int, float, type(None)) or (
                isinstance(value, np.ndarray) and not isinstance(node, ast.Compare)):
            return self.constant(value)    # (lanes: e.g. -l1, computed once)
        return node

    def is_zero(self, node) -> bool:
        """Whether ``node`` is a float zero known now: ``0.0`` or a float array of zeros
        (a coefficient that is zero in every lane)."""
        if isinstance(node, ast.Constant):
            return type(node.value) is float and node.value == 0.0
        if isinstance(node, ast.Name) and node.id in self.env:
            value = self.env[node.id]
            return (isinstance(value, np.ndarray) and value.dtype == np.float64
                    and value.size > 0 and not value.any())
        return False

    def without_zeros(self, node):
        """With ``drop_zeros``: the terms that a zero coefficient makes zero, dropped (``x *
        0 -> 0``, ``a + 0 -> a``, ``a - 0 -> a``, ``0 - a -> -a``), so that a zero gravity,
        surface component or force costs nothing. The same values but for the sign of a
        zero sum and a NaN or infinity that a dropped product would have carried (the
        divergence check finds those in the state); a zero may become the scalar ``0.0``
        where it was an array of zeros, so only for laws whose results are not indexed or
        written into (the plant's RK4 steps)."""
        if not self.drop_zeros or not isinstance(node, ast.BinOp):
            return node
        left, right = self.is_zero(node.left), self.is_zero(node.right)
        if isinstance(node.op, ast.Mult) and (left or right):
            return ast.Constant(0.0)
        if isinstance(node.op, (ast.Add, ast.Sub)) and right:
            return node.left
        if isinstance(node.op, ast.Add) and left:
            return node.right
        if isinstance(node.op, ast.Sub) and left:
            return ast.UnaryOp(ast.USub(), node.right)
        return node

    def name(self, stem: str) -> str:
        """A fresh name, assigned once (so that it may be aliased)."""
        n = f"{stem}_{next(self.fresh)}"
        self.single.add(n)
        return n

    def number(self, value) -> bool:
        """Whether ``value`` is never None: arithmetic, a comparison, a number, a name known
        to hold one or an entry of a sequence of numbers."""
        return (isinstance(value, (ast.BinOp, ast.UnaryOp, ast.Compare))
                or isinstance(value, ast.Constant) and value.value is not None
                or isinstance(value, ast.Name) and value.id in self.notnone
                or isinstance(value, ast.Subscript) and isinstance(value.value, ast.Name)
                and value.value.id in self.sequences)

    def store(self, name, value, out):
        """``name = value``, remembering whether ``name`` then holds a number."""
        out.append(ast.Assign([ast.Name(name, ast.Store())], value))
        if self.number(value):
            self.notnone.add(name)
        else:
            self.notnone.discard(name)

    def keyword(self, kw, scope, out, globs):
        return ast.keyword(kw.arg, self.expr(kw.value, scope, out, globs))

    def is_none(self, node, scope):
        """True / False where ``node``'s None-ness is known here, else None."""
        value = self.const_value(node, scope)
        if value is not _NO:
            return value is None
        if isinstance(node, ast.Name):
            got = scope.get(node.id)
            if isinstance(got, _Tuple):
                return False
            if isinstance(got, ast.Name) and got.id in self.notnone:
                return False
        return None

    # -- a call, expanded -------------------------------------------------------------------
    def inline(self, fn, call, scope, out, globs):
        done: list = []
        value = self.expand(fn, call, scope, done, globs)
        out.extend(done)                   # only when the whole call could be expanded
        return value

    def expand(self, fn, call, scope, out, globs):
        fdef = _definition(fn)
        params = [a.arg for a in fdef.args.args]
        defaults = dict(zip(params[len(params) - len(fn.__defaults__ or ()):],
                            fn.__defaults__ or ()))
        if fdef.args.kwonlyargs or any(isinstance(a, ast.Starred) for a in call.args):
            raise _Unsupported("arguments")
        given = dict(zip(params, call.args))
        for kw in call.keywords:
            if kw.arg is None or kw.arg not in params or kw.arg in given:
                raise _Unsupported("keywords")
            given[kw.arg] = kw.value
        inner: dict = {}
        tag = next(self.fresh)
        for name in params:
            if name in given:
                arg = self.expr(given[name], scope, out, globs)
            elif name in defaults:
                arg = self.constant(defaults[name])
            else:
                raise _Unsupported("missing argument")
            inner[name] = self.bind(arg, f"{name}_{tag}", out)
        result = f"_r{tag}"                # assigned once on every path
        self.single.add(result)
        done = self.body(fdef.body, inner, out, getattr(fn, "source_globals", fn.__globals__),
                         result, tag)
        if isinstance(done, _Tuple):
            return _expression(done)
        if done is not None:
            return done
        return ast.Name(result, ast.Load())

    def bind(self, arg, name, out):
        """A callee's parameter bound to the caller's (rewritten) argument."""
        if isinstance(arg, ast.Name) and arg.id in self.env:
            return _Const(self.env[arg.id])
        if isinstance(arg, (ast.Name, ast.Constant)):
            return arg
        if isinstance(arg, ast.Tuple) and not any(isinstance(e, ast.Starred)
                                                  for e in arg.elts):
            return _Tuple([self.simple(e, f"{name}{k}", out) for k, e in enumerate(arg.elts)])
        self.store(name, arg, out)
        return ast.Name(name, ast.Load())

    def body(self, stmts, scope, out, globs, result, tag):
        """Statements of a callee (``result`` its return value's name); returns the value
        as an expression when the body ends in one unconditional return, else None."""
        for i, st in enumerate(stmts):
            if isinstance(st, ast.Expr) and isinstance(st.value, ast.Constant):
                continue                                   # a docstring
            if isinstance(st, ast.Expr) and isinstance(st.value, ast.Call):
                value = self.expr(st.value, scope, out, globs)     # a check, say
                if not isinstance(value, (ast.Name, ast.Constant)):
                    out.append(ast.Expr(value))
                continue
            if isinstance(st, ast.Return):
                value = self.expr(st.value, scope, out, globs) if st.value else \
                    ast.Constant(None)
                if result is None:
                    out.append(ast.Return(value))
                    return None
                simple = self.simple(value, f"{result}_v", out)
                return simple
            if isinstance(st, ast.If):
                test = self.expr(st.test, scope, out, globs)
                if isinstance(test, ast.Constant):
                    branch = st.body if test.value else st.orelse
                    rest = branch + stmts[i + 1:]
                    return self.body(rest, scope, out, globs, result, tag)
                then, other = [], []
                then_scope, other_scope = dict(scope), dict(scope)
                if not any(isinstance(n, ast.Return) for n in ast.walk(st)):
                    # No return inside: both branches, then the names they set merged.
                    self.body(st.body, then_scope, then, globs, None, tag)
                    self.body(st.orelse, other_scope, other, globs, None, tag)
                    for key in set(then_scope) | set(other_scope):
                        a, b = then_scope.get(key), other_scope.get(key)
                        if a is b:
                            continue
                        canon = key if tag is None else self.name(f"{key}_{tag}_phi")
                        self.single.discard(canon)
                        for branch, value in ((then, a), (other, b)):
                            if isinstance(value, _Tuple):
                                value = _expression(value)
                            if isinstance(value, _Const):
                                value = self.constant(value.value)
                            if value is not None and not (isinstance(value, ast.Name)
                                                          and value.id == canon):
                                branch.append(ast.Assign([ast.Name(canon, ast.Store())],
                                                         value))
                        scope[key] = ast.Name(canon, ast.Load())
                        self.notnone.discard(canon)
                    out.append(ast.If(test, then or [ast.Pass()], other or [ast.Pass()]))
                    continue
                a = self.body(st.body + stmts[i + 1:], then_scope, then, globs, result, tag)
                b = self.body(st.orelse + stmts[i + 1:], other_scope, other, globs, result,
                              tag)
                for branch, value in ((then, a), (other, b)):
                    if value is not None:
                        self.assign_result(branch, result, value)
                out.append(ast.If(test, then or [ast.Pass()], other or [ast.Pass()]))
                return None
            if isinstance(st, ast.Assign):
                value = self.expr(st.value, scope, out, globs)
                if len(st.targets) > 1:            # a = b = value: evaluated once
                    value = _expression(self.simple(value, f"_m{next(self.fresh)}", out))
                for target in st.targets:
                    self.assign(target, value, scope, out, tag)
                continue
            raise _Unsupported(type(st).__name__)
        if result is not None:
            return ast.Constant(None)
        return None

    def simple(self, value, name, out):
        """``value`` as an expression cheap to repeat (a name, a constant or a tuple of
        them), assigning what is not."""
        if isinstance(value, (ast.Name, ast.Constant)):
            return value
        if isinstance(value, ast.Tuple):
            items = [self.simple(e, f"{name}{k}", out) for k, e in enumerate(value.elts)]
            return _Tuple(items)
        name = self.name(name)
        self.store(name, value, out)
        return ast.Name(name, ast.Load())

    def alias(self, value) -> bool:
        """Whether a name may stand for ``value`` (a constant or a name assigned once)."""
        return isinstance(value, ast.Constant) or (isinstance(value, ast.Name)
                                                    and value.id in self.single)

    def assign_result(self, out, result, value):
        if isinstance(value, _Tuple):
            value = _expression(value)
        out.append(ast.Assign([ast.Name(result, ast.Store())], value))

    def assign(self, target, value, scope, out, tag):
        if isinstance(target, ast.Name):
            if target.id == "_":
                return
            if isinstance(value, ast.Name) and value.id in self.env:
                scope[target.id] = _Const(self.env[value.id])     # e.g. any_ = ops.any
                return
            if tag is None:                        # the outer law keeps its names
                if isinstance(value, ast.Tuple) and all(
                        isinstance(e, (ast.Name, ast.Constant)) for e in value.elts):
                    scope[target.id] = _Tuple(value.elts)
                    return
                if self.alias(value):
                    scope[target.id] = value
                    return
                scope[target.id] = ast.Name(target.id, ast.Load())
                self.store(target.id, value, out)
                return
            name = f"{target.id}_{tag}_{next(self.fresh)}"
            simple = self.simple(value, name, out)
            scope[target.id] = simple
            return
        if isinstance(target, ast.Tuple):
            if isinstance(value, ast.Name) and isinstance(scope.get(value.id), _Tuple):
                value = _expression(scope[value.id])
            if isinstance(value, ast.Tuple) and len(value.elts) == len(target.elts) and \
                    all(isinstance(t, ast.Name) for t in target.elts):
                # Evaluated first, then bound (a simultaneous assignment).
                parts = [e if isinstance(e, (ast.Name, ast.Constant)) else
                         self.simple(e, f"_t{next(self.fresh)}", out) for e in value.elts]
                for t, e in zip(target.elts, parts):
                    self.assign(t, _expression(e)
                                if isinstance(e, _Tuple) else e, scope, out, tag)
                return
            if all(isinstance(t, ast.Name) for t in target.elts):
                names = []
                for t in target.elts:
                    n = f"{t.id}_{tag}_{next(self.fresh)}" if tag is not None else t.id
                    names.append(n)
                    scope[t.id] = ast.Name(n, ast.Load())
                    if isinstance(value, ast.Name) and value.id in self.sequences:
                        self.notnone.add(n)        # an entry of a sequence of numbers
                    else:
                        self.notnone.discard(n)
                    if tag is not None:
                        self.single.add(n)
                out.append(ast.Assign([ast.Tuple([ast.Name(n, ast.Store()) for n in names],
                                                 ast.Store())], value))
                return
        raise _Unsupported("assignment")


class _Const:
    __slots__ = ("value",)

    def __init__(self, value):
        self.value = value


class _Tuple:
    __slots__ = ("items",)

    def __init__(self, items):
        self.items = list(items)


_NO = object()



def _expression(value):
    """A :class:`_Tuple` (of names, constants or tuples of them) as a tuple expression."""
    if isinstance(value, _Tuple):
        return ast.Tuple([_expression(e) for e in value.items], ast.Load())
    return value


_MADE: collections.OrderedDict = collections.OrderedDict()
"""The laws generated lately, by their constants (:func:`systems.law_passes.constants_key`):
a block built again with equal constants (a test, a run of the same scenario) reuses its
code. Each is a pure function of its arguments and read-only constants."""
_MADE_MAX = 128


def inline_law(fn, numbers=(), expandable=False, drop_zeros=False, **bound):
    """:func:`_inline_law`, reused for equal constants (``_MADE``)."""
    try:
        key = (constants_key(fn), tuple(numbers), expandable, drop_zeros,
               constants_key(bound))
    except Unkeyed:
        return _inline_law(fn, numbers, expandable, drop_zeros, **bound)
    made = _MADE.get(key)
    if made is None:
        made = _MADE[key] = _inline_law(fn, numbers, expandable, drop_zeros, **bound)
        if len(_MADE) > _MADE_MAX:
            _MADE.popitem(last=False)
    else:
        _MADE.move_to_end(key)
    return made


def _inline_law(fn, numbers=(), expandable=False, drop_zeros=False, **bound):
    """``fn`` with the calls to other laws expanded and the arguments ``bound`` (by
    parameter name: the block's constants) fixed, compiled once (module docstring).
    ``numbers``: the parameters that are numbers or sequences of numbers (never None, so
    that a test ``x is None`` on them is decided); ``expandable``: the result may be expanded
    into a law that calls it (else it stays a call there: a large step is generated once);
    ``drop_zeros``: the terms of zero coefficients dropped (:meth:`_Builder.without_zeros`).
    Returns ``fn`` itself when nothing could be generated."""
    if not _inlinable(fn):
        return fn
    try:
        fdef = _definition(fn)
        params = [a.arg for a in fdef.args.args]
        b = _Builder((p for p in numbers if p in params and p not in bound), drop_zeros)
        scope = {name: _Const(value) if name in bound else ast.Name(name, ast.Load())
                 for name in params for value in (bound.get(name),)}
        out: list = []
        b.body(fdef.body, scope, out, getattr(fn, "source_globals", fn.__globals__), None,
               None)
    except (_Unsupported, OSError, TypeError, SyntaxError):
        return fn
    drop_dead(out)
    common_subexpressions(fdef.args, out, b.env)
    new = ast.FunctionDef(fdef.name, copy.deepcopy(fdef.args), out, [], None)
    new.args.defaults = [b.constant(d) for d in (fn.__defaults__ or ())]
    for a in new.args.args:
        a.annotation = None
    module = ast.fix_missing_locations(ast.Module([new], []))
    env = dict(b.env)
    try:
        exec(compile(module, f"<inlined {fn.__qualname__}>", "exec"), env)
    except (SyntaxError, TypeError, ValueError):
        return fn
    made = env[fdef.name]
    made.__doc__ = fn.__doc__
    if expandable:                        # so that it may be expanded in turn
        made.definition, made.source_globals = new, env
    return made
