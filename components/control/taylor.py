"""Truncated Taylor series in time (forward-mode jets), for analytic time derivatives.

A `Taylor` holds c[k] = f^(k)(t) / k!, k = 0..order, as one array of shape (order + 1, *shape).
Writing a formula once on Taylor objects gives its value and its first `order` time derivatives
by the product and chain rules, so the reference trajectories and the desired cable directions
are differentiated exactly instead of by hand-expanded (and error-prone) formulas.
Products of two series are Cauchy products, computed for all coefficient pairs at once and summed
along anti-diagonals (one matrix product), because the controller evaluates hundreds per step.
"""
from __future__ import annotations

import math

import numpy as np

from ..manifold import cross as _cross
from ..manifold import hat as _hat
from ..manifold import vee as _vee


def _antidiagonal_sums(n: int) -> np.ndarray:
    """S[k, i n + j] = 1 if i + j == k: sums the pair products into Cauchy coefficients."""
    S = np.zeros((n, n, n))
    for i in range(n):
        for j in range(n - i):
            S[i + j, i, j] = 1.0
    S = S.reshape(n, n * n)
    S.setflags(write=False)
    return S


_SUMS = tuple(_antidiagonal_sums(n) for n in range(1, 8))   # read-only: no module-level mutable state


def _antidiagonals(n: int) -> np.ndarray:
    return _SUMS[n - 1] if n <= len(_SUMS) else _antidiagonal_sums(n)


def _matmul(a: np.ndarray, b: np.ndarray, da: int, db: int) -> np.ndarray:
    """Broadcast matmul of coefficient stacks whose last da (db) axes are the operands (1: vector)."""
    if da == 1:
        return (a[..., None, :] @ b)[..., 0, :]
    if db == 1:
        return (a @ b[..., None])[..., 0]
    return a @ b


class Taylor:
    __array_priority__ = 1000  # ndarray @ Taylor and ndarray * Taylor defer to Taylor's reflected ops

    def __init__(self, coeffs):
        self.c = np.asarray(coeffs, dtype=float)

    @classmethod
    def from_derivs(cls, derivs) -> "Taylor":
        return cls([np.asarray(d, dtype=float) / math.factorial(k) for k, d in enumerate(derivs)])

    @classmethod
    def time(cls, t: float, order: int) -> "Taylor":
        """The independent variable itself: t + 1 dt."""
        return cls([t, 1.0] + [0.0] * (order - 1)) if order else cls([t])

    @property
    def order(self) -> int:
        return len(self.c) - 1

    @property
    def value(self) -> np.ndarray:
        return self.c[0]

    def derivs(self) -> list[np.ndarray]:
        return [x * math.factorial(k) for k, x in enumerate(self.c)]

    def truncate(self, order: int) -> "Taylor":
        return Taylor(self.c[:order + 1])

    def extend(self, coeff) -> "Taylor":
        """One more coefficient (Taylor-mode integration of an ODE)."""
        return Taylor(np.concatenate([self.c, np.asarray(coeff, dtype=float)[None]]))

    def d(self) -> "Taylor":
        """Time derivative (one order less)."""
        k = np.arange(1, len(self.c)).reshape((-1,) + (1,) * (self.c.ndim - 1))
        return Taylor(self.c[1:] * k)

    def map(self, linear) -> "Taylor":
        """Apply a linear map to every coefficient (transpose, hat, slicing, sums...)."""
        return Taylor(np.stack([linear(x) for x in self.c]))

    def reshape(self, *shape) -> "Taylor":
        """Every coefficient reshaped (what map(lambda c: c.reshape(shape)) gives, in one call)."""
        return Taylor(self.c.reshape((len(self.c),) + shape))

    def sum(self, axis: int) -> "Taylor":
        """Every coefficient summed over its axis `axis` (>= 0)."""
        return Taylor(np.sum(self.c, axis=axis + 1))

    def column(self) -> "Taylor":
        """Every coefficient with a new last axis of length 1 (for broadcasting over rows)."""
        return Taylor(self.c[..., None])

    def _pairs(self, other: "Taylor", op) -> "Taylor":
        n = min(len(self.c), len(other.c))
        a, b = self.c[:n], other.c[:n]
        P = op(a.reshape((n, 1) + a.shape[1:]), b.reshape((1, n) + b.shape[1:]))
        return Taylor((_antidiagonals(n) @ P.reshape(n * n, -1)).reshape((n,) + P.shape[2:]))

    # -- arithmetic ---------------------------------------------------------------------------
    def __add__(self, other):
        if isinstance(other, Taylor):
            n = min(len(self.c), len(other.c))
            return Taylor(self.c[:n] + other.c[:n])
        if np.shape(other) == self.c.shape[1:]:  # no broadcasting: add to the value only
            c = self.c.copy()
            c[0] = c[0] + other
            return Taylor(c)
        c = np.array(np.broadcast_arrays(self.c, np.asarray(other, dtype=float)[None])[0])
        c[0] = c[0] + other
        return Taylor(c)

    __radd__ = __add__

    def __neg__(self):
        return Taylor(-self.c)

    def __sub__(self, other):
        if isinstance(other, Taylor):  # a - b is a + (-b) exactly in IEEE arithmetic
            n = min(len(self.c), len(other.c))
            return Taylor(self.c[:n] - other.c[:n])
        return self + (-other)

    def __rsub__(self, other):
        return (-self) + other

    def __mul__(self, other):
        if isinstance(other, Taylor):
            return self._pairs(other, np.multiply)
        return Taylor(self.c * np.asarray(other, dtype=float))

    __rmul__ = __mul__

    def __matmul__(self, other):
        da = self.c.ndim - 1
        if isinstance(other, Taylor):
            return self._pairs(other, lambda a, b: _matmul(a, b, da, other.c.ndim - 1))
        return Taylor(_matmul(self.c, np.asarray(other, dtype=float), da, np.ndim(other)))

    def __rmatmul__(self, other):
        return Taylor(_matmul(np.asarray(other, dtype=float), self.c, np.ndim(other), self.c.ndim - 1))

    def __truediv__(self, other):
        if not isinstance(other, Taylor):
            return Taylor(self.c / np.asarray(other, dtype=float))
        n = min(len(self.c), len(other.c))
        b, q = other.c, []
        for k in range(n):
            q.append((self.c[k] - sum(b[i] * q[k - i] for i in range(1, k + 1))) / b[0])
        return Taylor(q)

    def __rtruediv__(self, other):
        return lift(other, self.order) / self

    def __getitem__(self, index):
        return Taylor(self.c[(slice(None),) + (index if isinstance(index, tuple) else (index,))])

    @property
    def T(self) -> "Taylor":
        return Taylor(np.swapaxes(self.c, -1, -2))


# -- functions ----------------------------------------------------------------------------------
def lift(x, order: int) -> Taylor:
    """A constant as a series (zero derivatives)."""
    x = np.asarray(x, dtype=float)
    return Taylor(np.concatenate([x[None], np.zeros((order,) + x.shape)]))


def stack(items, axis: int = 0) -> Taylor:
    """Stack series (or constants) of equal shape along a new axis."""
    n = min(x.order for x in items if isinstance(x, Taylor))
    items = [x.truncate(n) if isinstance(x, Taylor) else lift(x, n) for x in items]
    return Taylor(np.stack([x.c for x in items], axis=axis + 1 if axis >= 0 else axis))


def concat(items) -> Taylor:
    """Join vector series end to end."""
    n = min(x.order for x in items)
    return Taylor(np.concatenate([x.c[:n + 1] for x in items], axis=-1))


def cross(a, b) -> Taylor:
    if not isinstance(a, Taylor):
        a = lift(a, b.order)
    if not isinstance(b, Taylor):
        b = lift(b, a.order)
    return a._pairs(b, _cross)


def dot(a: Taylor, b) -> Taylor:
    """Sum over the last axis of a * b."""
    return Taylor(np.sum((a * b).c, axis=-1))


def hat(w: Taylor) -> Taylor:
    return Taylor(_hat(w.c))


def vee(S: Taylor) -> Taylor:
    return Taylor(_vee(S.c))


def sqrt(a: Taylor) -> Taylor:
    s = [np.sqrt(a.c[0])]
    for k in range(1, len(a.c)):
        s.append((a.c[k] - sum(s[i] * s[k - i] for i in range(1, k))) / (2.0 * s[0]))
    return Taylor(s)


def norm(a: Taylor) -> Taylor:
    """Euclidean norm over the last axis (a must not vanish)."""
    return sqrt(dot(a, a))


def sin_cos(u: Taylor) -> tuple[Taylor, Taylor]:
    s, c = [np.sin(u.c[0])], [np.cos(u.c[0])]
    for k in range(1, len(u.c)):
        s.append(sum(j * u.c[j] * c[k - j] for j in range(1, k + 1)) / k)
        c.append(-sum(j * u.c[j] * s[k - j] for j in range(1, k + 1)) / k)
    return Taylor(s), Taylor(c)


def atan2(y: Taylor, x: Taylor) -> Taylor:
    """Angle of (x, y), from theta' = (x y' - y x') / (x^2 + y^2) integrated term by term."""
    n = min(x.order, y.order)
    theta0 = np.arctan2(y.c[0], x.c[0])
    if n == 0:
        return Taylor([theta0])
    xs, ys = x.truncate(n - 1), y.truncate(n - 1)
    rate = (xs * y.d() - ys * x.d()) / (xs * xs + ys * ys)
    return Taylor([theta0] + [r / (k + 1) for k, r in enumerate(rate.c)])


def polyval(coeffs, x: Taylor) -> Taylor:
    """sum_k coeffs[k] x^k by Horner's rule."""
    out = lift(np.full(np.shape(x.value), float(coeffs[-1])), x.order)
    for a in reversed(coeffs[:-1]):
        out = out * x + float(a)
    return out


def rotation_series(R0: np.ndarray, Omega: Taylor, order: int) -> Taylor:
    """R(t) with R' = R hat(Omega) (Omega in the body frame), to `order`, term by term."""
    R = Taylor([R0])
    W = hat(Omega)
    for k in range(order):
        R = R.extend((R @ W.truncate(k)).c[k] / (k + 1))
    return R
