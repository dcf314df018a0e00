"""Truncated Taylor series in time (forward-mode jets), for analytic time derivatives.

A `Taylor` holds c[k] = f^(k)(t) / k!, k = 0..order, each a numpy array of one shape. Writing a
formula once on Taylor objects gives its value and its first `order` time derivatives by the
product and chain rules, so the reference trajectories and the desired cable directions are
differentiated exactly instead of by hand-expanded (and error-prone) formulas.
"""
from __future__ import annotations

import math

import numpy as np

from ..manifold import cross as _cross
from ..manifold import hat as _hat
from ..manifold import vee as _vee


def _lift(x, order: int) -> "Taylor":
    return x if isinstance(x, Taylor) else Taylor([x] + [np.zeros(np.shape(x))] * order)


class Taylor:
    __array_priority__ = 1000  # ndarray @ Taylor and ndarray * Taylor defer to Taylor's reflected ops

    def __init__(self, coeffs):
        self.c = [np.asarray(x, dtype=float) for x in coeffs]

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

    def derivs(self) -> list[np.ndarray]:
        return [x * math.factorial(k) for k, x in enumerate(self.c)]

    @property
    def value(self) -> np.ndarray:
        return self.c[0]

    def truncate(self, order: int) -> "Taylor":
        return Taylor(self.c[:order + 1])

    def d(self) -> "Taylor":
        """Time derivative (one order less)."""
        return Taylor([(k + 1) * x for k, x in enumerate(self.c[1:])])

    def map(self, linear) -> "Taylor":
        """Apply a linear map to every coefficient (transpose, hat, slicing, stacking...)."""
        return Taylor([linear(x) for x in self.c])

    def _bilinear(self, other, op) -> "Taylor":
        n = self.order if not isinstance(other, Taylor) else min(self.order, other.order)
        a, b = self.c, _lift(other, n).c
        return Taylor([sum(op(a[i], b[k - i]) for i in range(k + 1)) for k in range(n + 1)])

    # -- arithmetic ---------------------------------------------------------------------------
    def __add__(self, other):
        if not isinstance(other, Taylor):
            return Taylor([self.c[0] + other] + self.c[1:])
        n = min(self.order, other.order)
        return Taylor([x + y for x, y in zip(self.c[:n + 1], other.c[:n + 1])])

    __radd__ = __add__

    def __neg__(self):
        return Taylor([-x for x in self.c])

    def __sub__(self, other):
        return self + (-other)

    def __rsub__(self, other):
        return (-self) + other

    def __mul__(self, other):
        if not isinstance(other, Taylor):
            return Taylor([x * other for x in self.c])
        return self._bilinear(other, np.multiply)

    __rmul__ = __mul__

    def __matmul__(self, other):
        if not isinstance(other, Taylor):
            return Taylor([x @ other for x in self.c])
        return self._bilinear(other, np.matmul)

    def __rmatmul__(self, other):
        return Taylor([other @ x for x in self.c])

    def __truediv__(self, other):
        if not isinstance(other, Taylor):
            return Taylor([x / other for x in self.c])
        n = min(self.order, other.order)
        b, q = other.c, []
        for k in range(n + 1):
            q.append((self.c[k] - sum(b[i] * q[k - i] for i in range(1, k + 1))) / b[0])
        return Taylor(q)

    def __rtruediv__(self, other):
        return _lift(np.asarray(other, dtype=float), self.order) / self

    def __getitem__(self, index):
        return self.map(lambda x: x[index])

    @property
    def T(self) -> "Taylor":
        return self.map(lambda x: np.swapaxes(x, -1, -2))


# -- functions ----------------------------------------------------------------------------------
def lift(x, order: int) -> Taylor:
    """A constant as a series (zero derivatives)."""
    return _lift(np.asarray(x, dtype=float), order)


def stack(items, axis: int = 0) -> Taylor:
    """Stack series (or constants) of equal shape along a new axis."""
    n = min(x.order for x in items if isinstance(x, Taylor))
    items = [lift(x, n) if not isinstance(x, Taylor) else x for x in items]
    return Taylor([np.stack([x.c[k] for x in items], axis=axis) for k in range(n + 1)])


def concat(items, axis: int = 0) -> Taylor:
    n = min(x.order for x in items)
    return Taylor([np.concatenate([x.c[k] for x in items], axis=axis) for k in range(n + 1)])


def cross(a, b) -> Taylor:
    return a._bilinear(b, _cross) if isinstance(a, Taylor) else (-b)._bilinear(a, _cross)


def dot(a: Taylor, b) -> Taylor:
    """Sum over the last axis of a * b."""
    return (a * b).map(lambda x: np.sum(x, axis=-1))


def hat(w: Taylor) -> Taylor:
    return w.map(_hat)


def vee(S: Taylor) -> Taylor:
    return S.map(_vee)


def sqrt(a: Taylor) -> Taylor:
    s = [np.sqrt(a.c[0])]
    for k in range(1, a.order + 1):
        s.append((a.c[k] - sum(s[i] * s[k - i] for i in range(1, k))) / (2.0 * s[0]))
    return Taylor(s)


def norm(a: Taylor) -> Taylor:
    """Euclidean norm over the last axis (a must not vanish)."""
    return sqrt(dot(a, a))


def sin_cos(u: Taylor) -> tuple[Taylor, Taylor]:
    s, c = [np.sin(u.c[0])], [np.cos(u.c[0])]
    for k in range(1, u.order + 1):
        s.append(sum(j * u.c[j] * c[k - j] for j in range(1, k + 1)) / k)
        c.append(-sum(j * u.c[j] * s[k - j] for j in range(1, k + 1)) / k)
    return Taylor(s), Taylor(c)


def atan2(y: Taylor, x: Taylor) -> Taylor:
    """Angle of (x, y), from theta' = (x y' - y x') / (x^2 + y^2) integrated term by term."""
    n = min(x.order, y.order)
    if n == 0:
        return Taylor([np.arctan2(y.c[0], x.c[0])])
    xs, ys = x.truncate(n - 1), y.truncate(n - 1)
    rate = (xs * y.d() - ys * x.d()) / (xs * xs + ys * ys)
    return Taylor([np.arctan2(y.c[0], x.c[0])] + [r / (k + 1) for k, r in enumerate(rate.c)])


def polyval(coeffs, x: Taylor) -> Taylor:
    """sum_k coeffs[k] x^k by Horner's rule."""
    out = lift(np.full(np.shape(x.value), float(coeffs[-1])), x.order)
    for a in reversed(coeffs[:-1]):
        out = out * x + float(a)
    return out
