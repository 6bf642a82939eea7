"""The arithmetic the physics is written against: numbers at run time, symbols when the native generator traces.

The physics modules (``components/tail/*.py``) are the single source of every model. They are plain numpy /
float code, except for the few operations that numbers and symbols cannot share — a sine, a branch, a linear
solve, an interpolation, a conversion to ``float`` — and the sums, which they take from here. Each function
looks at its argument:

- a Python/numpy number or a float array: the ordinary numeric path (``math``, numpy);
- a symbol (the type registered by :func:`register_symbolic`) or a numpy array of ``dtype=object`` holding
  symbols: the same operation on the symbols, so that running the physics on symbols records its expression
  graph. :mod:`biouuv.native` registers CasADi's ``SX`` and turns the graphs into C.

Same bits in both flavours: the generated C evaluates the traced operations in the order Python made them, so
the numeric path must not leave the order to a library. Matrix products and sums (:func:`dot`, :func:`total`)
run in index order (numpy's ``@`` calls BLAS, which reorders and fuses multiply-adds; its 1-D sums are
pairwise); the SPD solve (:func:`solve_spd`) is written out; powers are written as products (``pow`` is not
always correctly rounded). With these, the pythonfmu and the native runs of ``vcuuv_tracking`` agree to the
last bit on every recorded signal (tests/native/).

This module imports nothing symbolic itself (the pythonfmu FMUs bundle it and must not need CasADi): the
symbolic operations are the ones :func:`register_symbolic` installs. numpy object arrays carry the symbols
through the physics' own elementwise algebra (``+``, ``*``, ``np.outer``, slicing), written once for both.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from typing import Any

import numpy as np

_NUMBER = (float, int, np.floating, np.integer, bool, np.bool_)
_ADD = np.add.reduce  # ndarray.sum without its Python wrapper (the same reduction)


class _Symbolic:
    """The symbolic operations (installed by :func:`register_symbolic`; ``None`` until then)."""

    type: type | None = None
    cos: Callable[[Any], Any]
    sin: Callable[[Any], Any]
    sqrt: Callable[[Any], Any]
    if_else: Callable[[Any, Any, Any], Any]
    fmax: Callable[[Any, Any], Any]
    exp: Callable[[Any], Any]
    log: Callable[[Any], Any]


SYMBOLIC = _Symbolic()


def register_symbolic(
    symbol_type: type,
    *,
    cos: Callable[[Any], Any],
    sin: Callable[[Any], Any],
    sqrt: Callable[[Any], Any],
    if_else: Callable[[Any, Any, Any], Any],
    fmax: Callable[[Any, Any], Any],
    exp: Callable[[Any], Any] | None = None,
    log: Callable[[Any], Any] | None = None,
) -> None:
    """Install the symbolic scalar type and its operations (the native generator calls this once)."""
    SYMBOLIC.type = symbol_type
    SYMBOLIC.cos, SYMBOLIC.sin, SYMBOLIC.sqrt = cos, sin, sqrt
    SYMBOLIC.if_else, SYMBOLIC.fmax = if_else, fmax
    if exp is not None:
        SYMBOLIC.exp = exp
    if log is not None:
        SYMBOLIC.log = log


def is_symbolic(*values: Any) -> bool:
    """True if any value is a symbol, an object array or a sequence holding one (numbers: False, fast)."""
    for v in values:
        kind = type(v)
        if kind is float or kind is int or kind is bool or v is None:
            continue
        if kind is np.ndarray:
            if v.dtype == object:
                return True
            continue
        if isinstance(v, _NUMBER):
            continue
        if SYMBOLIC.type is not None and isinstance(v, SYMBOLIC.type):
            return True
        if isinstance(v, tuple | list) and is_symbolic(*v):
            return True
    return False


def scalar(x: Any) -> Any:
    """``float(x)`` for a number (the physics' float fast paths), the symbol itself otherwise."""
    if type(x) is float:
        return x
    return float(x) if isinstance(x, _NUMBER) or (isinstance(x, np.ndarray) and x.dtype != object) else x


def asarray(x: Any) -> np.ndarray:
    """``np.asarray(x, dtype=float)``, or an object array when ``x`` holds symbols."""
    if isinstance(x, np.ndarray):
        return x if x.dtype == float or x.dtype == object else x.astype(float)
    return np.asarray(x, dtype=object) if is_symbolic(x) else np.asarray(x, dtype=float)


def array(values: Any) -> np.ndarray:
    """``np.array(values)`` of floats, or of objects when any entry is a symbol."""
    return np.array(values, dtype=object) if is_symbolic(values) else np.array(values, dtype=float)


def zeros(shape: int | tuple[int, ...], like: Any = 0.0) -> np.ndarray:
    """Zeros of ``shape``; an object array (of float 0.0) when ``like`` is symbolic, so symbols fit in."""
    if is_symbolic(like):
        out = np.empty(shape, dtype=object)
        out.fill(0.0)
        return out
    return np.zeros(shape)


def _elementwise(op: Callable[[Any], Any], x: Any) -> Any:
    if isinstance(x, np.ndarray):
        out = np.empty(x.shape, dtype=object)
        for idx, v in np.ndenumerate(x):
            out[idx] = op(v)
        return out
    return op(x)


def _unary(name: str, number_op: Callable[[float], float], array_op: np.ufunc) -> Callable[[Any], Any]:
    """The function ``name`` of numbers (``number_op``, e.g. ``math.cos``), float arrays (``array_op``) and
    symbols (the registered symbolic operation of that name), elementwise in object arrays."""

    def op(x: Any) -> Any:
        if type(x) is float or isinstance(x, _NUMBER):
            return number_op(x)
        if isinstance(x, np.ndarray) and x.dtype != object:
            return array_op(x)
        symbolic = getattr(SYMBOLIC, name)
        return _elementwise(lambda v: number_op(v) if isinstance(v, _NUMBER) else symbolic(v), x)

    op.__name__ = op.__qualname__ = name
    op.__doc__ = f"{name} x (``math.{name}`` for a number, numpy for a float array, the symbol's {name} otherwise)."
    return op


cos = _unary("cos", math.cos, np.cos)
sin = _unary("sin", math.sin, np.sin)
sqrt = _unary("sqrt", math.sqrt, np.sqrt)
exp = _unary("exp", math.exp, np.exp)  # the hull's ITTC line (log) and the heading filter (exp), issue 18
log = _unary("log", math.log, np.log)


def choose(condition: Any, if_true: Callable[[], Any], if_false: Callable[[], Any]) -> Any:
    """``if_true()`` if ``condition`` else ``if_false()``.

    A number: only the chosen branch is evaluated (a Python ``if``). A symbol: both are traced and the result
    selects between them element by element (an unselected branch's inf or NaN does not leak through).
    Both branches must then return values of the same shape (scalars, arrays or tuples of them).
    """
    if not is_symbolic(condition):
        return if_true() if condition else if_false()
    return _select(condition, if_true(), if_false())


def _select(condition: Any, a: Any, b: Any) -> Any:
    if isinstance(a, tuple):
        parts = [_select(condition, x, y) for x, y in zip(a, b, strict=True)]
        return tuple(parts) if type(a) is tuple else type(a)(*parts)  # a NamedTuple takes its fields
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.broadcast_arrays(np.asarray(a, dtype=object), np.asarray(b, dtype=object))
        out = np.empty(a.shape, dtype=object)
        for idx in np.ndindex(a.shape):
            x, y = a[idx], b[idx]
            same = isinstance(x, _NUMBER) and isinstance(y, _NUMBER) and _same_number(x, y)
            out[idx] = x if same else SYMBOLIC.if_else(condition, x, y)  # equal numbers: no select (zeros stay 0.0)
        return out
    return SYMBOLIC.if_else(condition, a, b)


def _same_number(x: Any, y: Any) -> bool:
    return x == y and math.copysign(1.0, x) == math.copysign(1.0, y)


def maximum(x: Any, y: Any) -> Any:
    """Elementwise max(x, y) (``np.maximum`` for numbers)."""
    if not is_symbolic(x, y):
        return np.maximum(x, y)
    x, y = np.broadcast_arrays(np.asarray(x, dtype=object), np.asarray(y, dtype=object))
    out = np.empty(x.shape, dtype=object)
    for idx in np.ndindex(x.shape):
        out[idx] = SYMBOLIC.fmax(x[idx], y[idx])
    return out


def indicator(x: Any, op: str, y: Any) -> Any:
    """1.0 where ``x op y`` holds (op one of ``>=``, ``>``), else 0.0, broadcast (a float array for numbers)."""
    if not is_symbolic(x, y):
        return (np.greater_equal(x, y) if op == ">=" else np.greater(x, y)).astype(float)
    x, y = np.broadcast_arrays(np.asarray(x, dtype=object), np.asarray(y, dtype=object))
    out = np.empty(x.shape, dtype=object)
    for idx in np.ndindex(x.shape):
        a, b = x[idx], y[idx]
        if isinstance(a, _NUMBER) and isinstance(b, _NUMBER):
            out[idx] = float(a >= b if op == ">=" else a > b)
        else:
            out[idx] = SYMBOLIC.if_else(a >= b if op == ">=" else a > b, 1.0, 0.0)
    return out


def interp(x: Any, xp: Any, fp: Any) -> Any:
    """Piecewise-linear interpolation (``np.interp`` for numbers; clamped to the end values outside [xp₀, xpₙ]).

    Symbols: on segment j, fp_j + (fp_{j+1} − fp_j)/(xp_{j+1} − xp_j) (x − xp_j) (numpy's formula), the segment
    chosen by comparisons; ``xp`` increasing.
    """
    if not is_symbolic(x, xp, fp):
        return np.interp(x, xp, fp)
    xs = list(xp)
    fs = list(fp)

    def one(v: Any) -> Any:
        out = fs[-1]
        for j in range(len(xs) - 2, -1, -1):  # the first segment whose right end lies beyond v wins
            seg = fs[j] + (fs[j + 1] - fs[j]) / (xs[j + 1] - xs[j]) * (v - xs[j])
            out = SYMBOLIC.if_else(v < xs[j + 1], seg, out)
        return SYMBOLIC.if_else(v < xs[0], fs[0], out)

    if isinstance(x, np.ndarray):
        return _elementwise(one, x)
    return one(x)


def _ordered_sum(products: np.ndarray, out_shape: tuple[int, ...]) -> Any:
    """Σ over the first axis of ``products`` (K, ...), in the order k = 0, 1, …, K−1: ((p₀ + p₁) + p₂) + ….

    numpy sums a C-ordered 2-D array's first axis row by row, in order, for floats and objects alike; its 1-D
    float sums are pairwise. One column is therefore padded to two, so every sum runs in order.
    """
    k = products.shape[0]
    flat = products if products.ndim == 2 and products.flags.c_contiguous else None
    if flat is None:
        flat = np.ascontiguousarray(products).reshape(k, -1)
    m = flat.shape[1]
    if m == 1:
        flat = np.concatenate((flat, np.zeros((k, 1), dtype=flat.dtype)), axis=1)
        out = _ADD(flat, axis=0)
        return out[0] if not out_shape else out[:1].reshape(out_shape)
    out = _ADD(flat, axis=0)
    return out if len(out_shape) == 1 else out.reshape(out_shape)


def _as_array(a: Any) -> np.ndarray:
    if type(a) is np.ndarray:
        return a
    return np.asarray(a, dtype=object if is_symbolic(a) else float)


def dot(a: Any, b: Any) -> Any:
    """``a @ b`` for a (..., K) and b (K,) or (K, N), with every contraction summed in the order k = 0, 1, ….

    The products are exact IEEE products and the sums run in a fixed order, for numbers and for symbols, so the
    generated C (which evaluates the traced expressions in that order) gives the same bits as numpy (whose
    ``@`` calls BLAS, free to reorder and to fuse multiply-adds).
    """
    if type(a) is not np.ndarray:
        a = _as_array(a)
    if type(b) is not np.ndarray:
        b = _as_array(b)
    k = a.shape[-1]
    if b.shape[0] != k:
        raise ValueError(f"dot: shapes {a.shape} and {b.shape} do not align")
    if a.dtype == object or b.dtype == object:
        return _symbolic_dot(a, b)
    an, bn = a.ndim, b.ndim
    if an == 1 and bn == 2:  # the common cases first, summed directly (numpy's 2-D axis-0 sum runs in order)
        if b.shape[1] > 1:
            return _ADD(np.multiply(a[:, None], b, order="C"), axis=0)
        return _ordered_sum(np.multiply(a[:, None], b, order="C"), b.shape[1:])
    if an == 2 and bn == 1:
        if a.shape[0] > 1:
            return _ADD(np.multiply(a.T, b[:, None], order="C"), axis=0)
        return _ordered_sum(np.multiply(a.T, b[:, None], order="C"), a.shape[:1])
    if an == 1:  # both vectors, a scalar: ((a₀b₀ + a₁b₁) + a₂b₂) + …
        if a.dtype != object and b.dtype != object:
            terms = (a * b).tolist()
            acc = terms[0]
            for term in terms[1:]:
                acc = acc + term
            return acc
        return _ordered_sum(a * b, ())
    if an == 2 and bn == 2:
        return _ordered_sum(np.multiply(a.T[:, :, None], b[:, None, :], order="C"), (a.shape[0], b.shape[1]))
    if bn == 1:
        products = np.multiply(np.moveaxis(a, -1, 0), b.reshape((k,) + (1,) * (an - 1)), order="C")
        return _ordered_sum(products, a.shape[:-1])
    shape = (k,) + (1,) * (an - 1) + b.shape[1:]
    products = np.multiply(np.moveaxis(a, -1, 0)[..., None], b.reshape(shape), order="C")
    return _ordered_sum(products, a.shape[:-1] + b.shape[1:])


def _is_number(v: Any, value: float) -> bool:
    return (type(v) is float or isinstance(v, _NUMBER)) and v == value


def _symbolic_dot(a: np.ndarray, b: np.ndarray) -> Any:
    """:func:`dot` of object arrays (symbols): the same ordered sums, without the products by a literal 0 or 1.

    A structural zero (a number 0.0 in the array, e.g. the Kalman filter's Jacobian's empty blocks) contributes
    ±0 to the numeric sum, which leaves every other sum unchanged (x + ±0 = x), so the traced sum skips it;
    1.0·x = x exactly. Only the sign of a zero result and a NaN that a skipped 0·∞ would make can differ.
    (The 12-state filter's step: 88 k → ~40 k instructions.)
    """
    k = a.shape[-1]
    left = a.reshape(-1, k)
    right = b.reshape(k, -1)
    out = np.empty((left.shape[0], right.shape[1]), dtype=object)
    for i in range(left.shape[0]):
        row = left[i]
        for j in range(right.shape[1]):
            acc: Any = None
            for kk in range(k):
                x, y = row[kk], right[kk, j]
                if _is_number(x, 0.0) or _is_number(y, 0.0):
                    continue
                term = y if _is_number(x, 1.0) else x if _is_number(y, 1.0) else x * y
                acc = term if acc is None else acc + term
            out[i, j] = 0.0 if acc is None else acc
    shape = a.shape[:-1] + b.shape[1:]
    return out[0, 0] if not shape else out.reshape(shape)


def total(a: Any, axis: int | None = None) -> Any:
    """``np.sum(a, axis)`` summed in index order (see :func:`dot`)."""
    a = _as_array(a)
    if axis is None:
        return _ordered_sum(a.reshape(-1), ())
    moved = np.moveaxis(a, axis, 0)
    return _ordered_sum(moved, moved.shape[1:])


def solve_spd(a: Any, b: Any) -> Any:
    """x with a x = b for a symmetric positive definite ``a`` (n×n, b of n, or n×m: m right-hand sides):
    a = L Lᵀ, then two triangular solves per column.

    Written out, so numbers (Python floats) and symbols (the generated C) take the same IEEE operations in the
    same order (every sum starts from 0.0 and adds in index order); L is factored once for all the columns,
    and each column takes the operations of the one-column solve. Numbers: ``None`` if ``a`` is not positive
    definite (the caller falls back to LU); symbols: the square root of a negative pivot gives NaN, which the
    native FMU reports as a discarded step.
    """
    symbolic = is_symbolic(a, b)
    dtype = object if symbolic else float
    rows = np.asarray(a, dtype=dtype).tolist()
    rhs = np.asarray(b, dtype=dtype)
    columns = [rhs.ravel().tolist()] if rhs.ndim == 1 else rhs.T.tolist()
    x = _cholesky_solver(len(rows), len(columns))(rows, columns, sqrt if symbolic else math.sqrt, not symbolic)
    if x is None:
        return None
    return np.array(x[0], dtype=dtype) if rhs.ndim == 1 else np.array(x, dtype=dtype).T


@lru_cache(maxsize=16)
def _cholesky_solver(n: int, m: int = 1) -> Callable[..., list[Any] | None]:
    """The n×n Cholesky solve of m columns as straight-line Python (written once per (n, m); 4× faster than
    loops at n = 4).

    l_jj = √(a_jj − Σ_{k<j} l_jk²), l_ij = (a_ij − Σ_{k<j} l_ik l_jk) / l_jj, then per column L y = b,
    Lᵀ x = y; every Σ starts from 0.0 and adds in index order.
    """

    def chain(terms: list[str]) -> str:
        acc = "0.0"
        for term in terms:
            acc = f"({acc} + {term})"
        return acc

    lines = ["def solve(a, b, sqrt, check):"]
    for i in range(n):
        lines.append(f"    {', '.join(f'a{i}_{j}' for j in range(n))}, = a[{i}]")
    for j in range(n):
        lines.append(f"    d = a{j}_{j} - {chain([f'l{j}_{k} * l{j}_{k}' for k in range(j)])}")
        lines.append("    if check and not d > 0.0:\n        return None")
        lines.append(f"    l{j}_{j} = sqrt(d)")
        for i in range(j + 1, n):
            lines.append(f"    l{i}_{j} = (a{i}_{j} - {chain([f'l{i}_{k} * l{j}_{k}' for k in range(j)])}) / l{j}_{j}")
    lines.append("    out = []")
    lines.append("    for column in b:")
    lines.append(f"        {', '.join(f'b{i}' for i in range(n))}, = column")
    for i in range(n):
        lines.append(f"        y{i} = (b{i} - {chain([f'l{i}_{k} * y{k}' for k in range(i)])}) / l{i}_{i}")
    for i in range(n - 1, -1, -1):
        lines.append(f"        x{i} = (y{i} - {chain([f'l{k}_{i} * x{k}' for k in range(i + 1, n)])}) / l{i}_{i}")
    lines.append(f"        out.append([{', '.join(f'x{i}' for i in range(n))}])")
    lines.append("    return out")
    namespace: dict[str, Any] = {}
    exec("\n".join(lines), namespace)  # our own text, built above
    return namespace["solve"]


# -- discrete operations and seeded draws (issue 18, the tail's sensor and disturbance) -------------------------
class _Discrete:
    """Symbolic floor/fmin/copysign/fmod and the draw hook (installed by :func:`register_discrete`)."""

    floor: Callable[[Any], Any]
    fmin: Callable[[Any, Any], Any]
    copysign: Callable[[Any, Any], Any]
    fmod: Callable[[Any, Any], Any]
    draws: Callable[[Any, int, Any, int], Any]


DISCRETE = _Discrete()


def register_discrete(
    *,
    floor: Callable[[Any], Any],
    fmin: Callable[[Any, Any], Any],
    copysign: Callable[[Any, Any], Any],
    fmod: Callable[[Any, Any], Any],
    draws: Callable[[Any, int, Any, int], Any],
) -> None:
    """Install the symbolic discrete operations and the seeded-draw primitive (the native generator, once)."""
    DISCRETE.floor, DISCRETE.fmin, DISCRETE.copysign, DISCRETE.fmod = floor, fmin, copysign, fmod
    DISCRETE.draws = draws


def floor(x: Any) -> Any:
    """⌊x⌋: ``math.floor`` (an int) for a number, the symbol's floor (C ``floor``) otherwise."""
    if not is_symbolic(x):
        return math.floor(x)
    return _elementwise(DISCRETE.floor, x)


def _rint_symbolic(v: Any) -> Any:
    """Round half to even, written with floor: f = ⌊v⌋, r = v − f (exact for |v| < 2⁵², an integer beyond),
    f + 1 if r > ½, f if r < ½, the even one of f, f + 1 at r = ½; the sign of v kept (rint(−0.3) = −0.0)."""
    f = DISCRETE.floor(v)
    r = v - f
    odd = DISCRETE.fmod(f, 2.0) != 0.0
    up = SYMBOLIC.if_else(r > 0.5, 1.0, SYMBOLIC.if_else(r < 0.5, 0.0, SYMBOLIC.if_else(odd, 1.0, 0.0)))
    return DISCRETE.copysign(f + up, v)


def rint(x: Any) -> Any:
    """Round to the nearest integer, halves to even (``np.rint``; the C of the native FMUs gives the same bits)."""
    if not is_symbolic(x):
        return np.rint(x)
    return _elementwise(lambda v: np.rint(v) if isinstance(v, _NUMBER) else _rint_symbolic(v), x)


def clip(x: Any, lo: float, hi: float) -> Any:
    """min(max(x, lo), hi) elementwise (``np.clip`` for numbers)."""
    if not is_symbolic(x, lo, hi):
        return np.clip(x, lo, hi)
    return _elementwise(lambda v: DISCRETE.fmin(SYMBOLIC.fmax(v, lo), hi), x)


def unit_uniforms(seed: Any, stream: int, first: Any, count: int) -> Any:
    """Draws u_first … u_(first+count−1) ∈ [−1, 1) of the counter-based generator (:mod:`.counter_rng`).

    Numbers: :func:`.counter_rng.unit_uniforms`. Symbols (a traced seed or index): ``count`` fresh symbols
    that the native runtime fills from ``counter_rng.h`` (the same Philox words) before the traced function
    runs; ``stream`` and ``count`` are fixed at generation.
    """
    if not is_symbolic(seed, first):
        from .counter_rng import unit_uniforms as draws

        return draws(int(seed), stream, int(first), count)
    return DISCRETE.draws(seed, int(stream), first, int(count))


# -- scalar min, max and an eager select (issue 18, the hydraulic actuator's valve and supply branches) ---------
def smin(a: Any, b: Any) -> Any:
    """min(a, b) of two scalars: the builtin for numbers, C ``fmin`` for symbols (the same for non-NaN values)."""
    if not is_symbolic(a, b):
        return min(a, b)
    return DISCRETE.fmin(a, b)


def smax(a: Any, b: Any) -> Any:
    """max(a, b) of two scalars: the builtin for numbers, C ``fmax`` for symbols (the same for non-NaN values)."""
    if not is_symbolic(a, b):
        return max(a, b)
    return SYMBOLIC.fmax(a, b)


def select(condition: Any, if_true: Any, if_false: Any) -> Any:
    """``if_true if condition else if_false`` of two already computed scalars (numbers: the Python expression;
    a symbolic condition: ``if_else``). Use :func:`choose` when a branch must not be evaluated."""
    if not is_symbolic(condition):
        return if_true if condition else if_false
    return SYMBOLIC.if_else(condition, if_true, if_false)


# -- refusals with a reason (the native FMUs' initialisation names why a parameter combination is refused) ------
class _Refusals:
    """The hook that records a traced refusal (installed by :func:`register_refusal`; ``None`` until then)."""

    record: Callable[[Any, str, Any], None] | None = None


REFUSALS = _Refusals()


def register_refusal(record: Callable[[Any, str, Any], None]) -> None:
    """Install the recorder of traced refusals (the native generator, once)."""
    REFUSALS.record = record


def refuse(condition: Any, message: str, value: Any = None) -> Any:
    """A parameter combination ``setup`` refuses when ``condition`` holds, with the reason ``message``.

    Numbers: returns ``bool(condition)`` (the caller raises its own error, which can quote every value).
    Symbols: recorded for the native FMU, whose initialisation then fails logging ``message`` (and
    ``value``, a number or expression of the parameters, as "(got …)"); returns ``condition``.
    """
    if not is_symbolic(condition):
        return bool(condition)
    if REFUSALS.record is not None:
        REFUSALS.record(condition, message, value)
    return condition
