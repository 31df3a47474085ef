"""Scalar root finding without SciPy: Brent's method, step for step as ``scipy.optimize.brentq``.

Loading the model (every command, every node start) needs a few balance
pressures of the valve fit (:func:`pneu_sim.model.valve.balance_pressure`).  Importing
``scipy.optimize`` for them cost 0.5-1.7 s on this machine, more than all the
rest of the loading.  :func:`brentq` is a line-by-line port of SciPy's C
implementation (``scipy/optimize/Zeros/brentq.c``, itself after R. P. Brent,
*Algorithms for Minimization Without Derivatives*, Prentice-Hall 1973, ch. 4):
the same iterates in the same IEEE double arithmetic, so it returns the very
same float (a test compares them bit for bit), and every figure computed from a
balance pressure stays what it was.
"""
from __future__ import annotations

import math
from collections.abc import Callable


class RootError(ValueError):
    """The interval does not bracket a root, or the iteration did not converge."""


def brentq(f: Callable[[float], float], a: float, b: float, xtol: float = 2e-12,
           rtol: float = 4 * 2.220446049250313e-16, maxiter: int = 100) -> float:
    """Root of ``f`` in ``[a, b]`` (``f(a)`` and ``f(b)`` of opposite signs).

    Parameters
    ----------
    f : callable
        ``f(x) -> float``.
    a, b : float
        Bracket, same unit as the root.
    xtol, rtol : float
        Absolute and relative tolerance: converged when the bracket's half
        width is below ``(xtol + rtol |x|) / 2``.
    maxiter : int
        Most iterations.

    Raises
    ------
    RootError
        No sign change over ``[a, b]``, or no convergence within ``maxiter``.
    """
    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre = float(f(xpre))
    fcur = float(f(xcur))
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise RootError(f"f(a) and f(b) must have opposite signs (a = {a!r}, b = {b!r})")
    for _ in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk = xpre
            fblk = fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate (inverse quadratic)
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):  # good short step
                spre = scur
                scur = stry
            else:  # bisect
                spre = sbis
                scur = sbis
        else:  # bisect
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = float(f(xcur))
    raise RootError(f"no convergence in {maxiter} iterations")
