"""Light intensity Phi(x, y, t) at element centres (docs/model.md, "BZ reaction" and "SP gels").

Three patterns, each with ``evaluate(centroids, t, out)`` filling one value per
element: :class:`UniformLight`, :class:`MaskLight` (a photomask: a 2-D array of
intensities over the x-y plane, nearest cell, zero outside) and
:class:`MovingStripe` (a band of given width moving at a given speed along a
direction in the x-y plane, optionally re-entering with a period).
:class:`SwitchedLight` wraps any of them to switch it on after ``t_on`` and off
after ``t_off`` (zero intensity outside ``t_on < t <= t_off``).  A gel with no light has
``light = None`` and its reaction kernels take a length-0 array, so it carries no
light cost.  Above about Phi = 3e-4 a lone BZ gel with a no-flux surface stops
oscillating; in a box of solution it takes about 3e-3, and a gel of the four-gel square,
fed activator by its neighbours, about 2e-2 (docs/model.md, "BZ reaction").
"""

from __future__ import annotations

import math

import numpy as np

from gel_errors import ParameterError, require_finite
from gel_errors.ranges import Range

#: when a switched light goes on and off (T0), declared once: the light and the scene's
#: ``t_on`` and ``t_off`` keys (:mod:`experiments.scenes.keys`) use them
T_ON = Range("t_on", low=0.0, unit="T0")
T_OFF = Range("t_off", low="t_on", low_open=True, unit="T0",
              suffix=", or leave it out (never off)")


def _intensity(value, name="intensity"):
    x = require_finite(name, value)
    if x < 0.0:
        raise ParameterError(name, value, f"{name} >= 0")
    return x


class UniformLight:
    def __init__(self, intensity):
        self.intensity = _intensity(intensity)

    def evaluate(self, centroids, t, out):
        out.fill(self.intensity)
        return out


class MaskLight:
    """Intensity ``mask[i, j]`` over cells ``origin + (i, j) * spacing`` of the x-y plane."""

    def __init__(self, mask, spacing=1.0, origin=(0.0, 0.0), intensity=1.0):
        arr = np.asarray(mask, dtype=np.float64)
        if arr.ndim != 2 or arr.size == 0:
            raise ParameterError("mask", f"shape {arr.shape}", "a non-empty 2-D array over x, y")
        if not np.isfinite(arr).all() or (arr < 0).any():
            raise ParameterError("mask", "negative or non-finite entries", "finite values >= 0")
        self.mask = arr * _intensity(intensity)
        self.spacing = require_finite("spacing", spacing)
        if self.spacing <= 0:
            raise ParameterError("spacing", spacing, "spacing > 0")
        self.origin = np.array([require_finite("origin", o) for o in origin], dtype=np.float64)

    @classmethod
    def from_shapes(cls, size, spacing=1.0, rectangles=(), discs=(), intensity=1.0,
                    invert=False):
        """A mask over ``size = (Lx, Ly)`` lit inside rectangles ``[x0, y0, x1, y1]``
        and discs ``[x, y, r]`` (or outside them with ``invert``)."""
        lx, ly = (require_finite("size", s) for s in size)
        if lx <= 0 or ly <= 0:
            raise ParameterError("size", size, "two lengths > 0")
        spacing = require_finite("spacing", spacing)
        if spacing <= 0:
            raise ParameterError("spacing", spacing, "spacing > 0")
        nx, ny = max(1, int(np.ceil(lx / spacing))), max(1, int(np.ceil(ly / spacing)))
        x = (np.arange(nx) + 0.5) * spacing
        y = (np.arange(ny) + 0.5) * spacing
        xx, yy = np.meshgrid(x, y, indexing="ij")
        lit = np.zeros((nx, ny), dtype=bool)
        for rect in rectangles:
            if len(rect) != 4:
                raise ParameterError("rectangles", rect, "[x0, y0, x1, y1]")
            x0, y0, x1, y1 = (require_finite("rectangles", v) for v in rect)
            lit |= (xx >= min(x0, x1)) & (xx < max(x0, x1)) & (yy >= min(y0, y1)) & (yy < max(y0, y1))
        for disc in discs:
            if len(disc) != 3 or disc[2] <= 0:
                raise ParameterError("discs", disc, "[x, y, r] with r > 0")
            cx, cy, r = (require_finite("discs", v) for v in disc)
            lit |= (xx - cx) ** 2 + (yy - cy) ** 2 <= r * r
        if invert:
            lit = ~lit
        return cls(lit.astype(float), spacing=spacing, intensity=intensity)

    def evaluate(self, centroids, t, out):
        idx = np.floor((centroids[:, :2] - self.origin) / self.spacing).astype(np.int64)
        inside = ((idx >= 0) & (idx < np.array(self.mask.shape))).all(axis=1)
        out.fill(0.0)
        out[inside] = self.mask[idx[inside, 0], idx[inside, 1]]
        return out


class MovingStripe:
    """A lit band ``|s - c(t)| <= width/2`` with ``s = x . e`` along direction e.

    ``c(t) = start + speed t``, or with ``period`` set, ``start + (speed t mod period)``
    so the stripe sweeps the same stretch again and again.  ``direction`` is an
    angle in degrees in the x-y plane (0 = +x).
    """

    def __init__(self, width, speed, intensity, direction=0.0, start=0.0, period=None):
        self.width = require_finite("width", width)
        if self.width <= 0:
            raise ParameterError("width", width, "width > 0")
        self.speed = require_finite("speed", speed)
        self.intensity = _intensity(intensity)
        angle = math.radians(require_finite("direction", direction))
        self.unit = np.array([math.cos(angle), math.sin(angle)])
        self.start = require_finite("start", start)
        self.period = None if period is None else require_finite("period", period)
        if self.period is not None and self.period <= 0:
            raise ParameterError("period", period, "period > 0 (or leave it out)")

    def centre(self, t):
        shift = self.speed * t
        if self.period is not None:
            shift = math.fmod(shift, self.period)
        return self.start + shift

    def evaluate(self, centroids, t, out):
        s = centroids[:, :2] @ self.unit
        lit = np.abs(s - self.centre(t)) <= 0.5 * self.width
        np.multiply(lit, self.intensity, out=out)
        return out


class SwitchedLight:
    """A light pattern switched on at ``t_on`` and off at ``t_off`` (T0).

    ``evaluate`` is the pattern's for ``t_on < t <= t_off`` and zero outside, so up to
    ``t_on`` a lit gel's chemistry sees exactly the zeros of a dark one.  The window is
    open at ``t_on`` because the world's symmetric step evaluates the light at its
    stages ``t + gamma dt`` and ``t + dt``: the step that ends at ``t_on`` stays dark,
    so the state at ``t_on`` is the dark run's, bit for bit, and the first lit step is
    the one that starts there (the explicit couplings, which evaluate the light at the
    step's start, light one step later).  The pattern keeps its own clock: a stripe
    switched on at ``t_on`` is where it would be at ``t_on`` had it been on from 0.

    Parameters
    ----------
    pattern : a light of this module (anything with ``evaluate(centroids, t, out)``)
    t_on : float
        The time the light goes on, >= 0 (0: on from the start, t = 0 included).
    t_off : float or None
        The time it goes off, > t_on; None: never.

    Raises
    ------
    ParameterError
        ``t_on`` negative or not finite, ``t_off`` not after ``t_on``.
    """

    def __init__(self, pattern, t_on=0.0, t_off=None):
        self.pattern = pattern
        self.t_on = T_ON.check(t_on)
        self.t_off = None if t_off is None else T_OFF.check(t_off, bounds={"t_on": self.t_on})

    def is_on(self, t) -> bool:
        """True when the light shines at time ``t``: ``t_on < t <= t_off``, and from
        ``t = 0`` on when ``t_on`` is 0 (on from the start, as the bare pattern)."""
        started = t >= 0.0 if self.t_on == 0.0 else t > self.t_on
        return started and (self.t_off is None or t <= self.t_off)

    def evaluate(self, centroids, t, out):
        if self.is_on(t):
            return self.pattern.evaluate(centroids, t, out)
        out.fill(0.0)
        return out
