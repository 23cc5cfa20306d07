"""Linear operators of the exponential integrator: one per cable element under the grip.

For each element e the transit equations are linearized at rest (finite differences of the
compiled accelerations, so the operator comes from the one model definition like everything
else) and diagonalized, A_e = V diag(lam) W. The integrator only needs *some* A_e: the scheme
is consistent for any matrix, and the closer A_e is to the true Jacobian the larger the steps.
A reference parameter set (e.g. the centre of a design's search box) can therefore serve a
whole population of absorber designs.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..model.contracts import Intervals, ModalArrays

__all__ = ["COND_MAX", "ModalOperators", "OperatorError", "element_operators"]


@dataclass(frozen=True)
class ModalOperators:
    """Diagonalized linear operators A_e = V diag(lam) W of the cable elements.

    Attributes
    ----------
    subdivisions : int
        Operators per cable element (operator ``e * subdivisions + j``: sub-interval j of e).
    lam : ndarray, complex, shape (n_operators, p)
        One eigenvalue per conjugate pair (Im > 0) and every real eigenvalue; operators with fewer
        entries (more conjugate pairs) are padded with inert entries (lam = -1, weight 0, zero rows).
    VrT, ViT : ndarray, shape (n_operators, p, 2n)
        Real and imaginary parts of the matching right eigenvectors (transposed: one per row).
    Wr, Wi : ndarray, shape (n_operators, p, 2n)
        Real and imaginary parts of the matching rows of V^-1.
    J : ndarray, shape (n_operators, n, 2n)
        Acceleration rows of A_e (the linearization, or the nearby matrix that replaced it; see
        :func:`element_operators`).
    wgt : ndarray, shape (n_operators, p)
        2 for a conjugate pair, 1 for a real eigenvalue, 0 for padding.
    cond : ndarray, shape (n_operators,)
        Condition numbers of the eigenvector matrices.
    Gh : ndarray, shape (n, n_rollers)
        q'' at rest per unit grip separation (integrated exactly by the integrator).
    """

    subdivisions: int
    lam: np.ndarray
    VrT: np.ndarray
    ViT: np.ndarray
    Wr: np.ndarray
    Wi: np.ndarray
    J: np.ndarray
    wgt: np.ndarray
    cond: np.ndarray
    Gh: np.ndarray

    def intervals(self, equations) -> Intervals:
        """Breakpoints refined by the sub-intervals, with the element and operator of each interval.

        Parameters
        ----------
        equations : rollerbattery.model.transit_equations.TransitEquations
            The equations the operators were built for.

        Returns
        -------
        Intervals
            ``breakpoints``, the cable element ``seg`` and the operator ``opi`` of each interval.
        """
        nt = equations.node_times
        k = self.subdivisions
        sub = [nt[e] + j * (nt[e + 1] - nt[e]) / k for e in range(len(nt) - 1) for j in range(1, k)]
        bp = np.unique(np.concatenate([equations.breakpoints, np.clip(sub, 0.0, equations.grip.duration)]))
        keep = np.concatenate([[True], np.diff(bp) > 1e-9 * (1.0 + bp[-1])])
        bp = bp[keep]
        bp[-1] = equations.grip.duration
        mids = 0.5 * (bp[:-1] + bp[1:])
        seg = np.array([equations.segment(t) for t in mids], dtype=np.int64)
        frac = (mids - nt[seg]) / (nt[seg + 1] - nt[seg])
        opi = (seg * k + np.minimum((frac * k).astype(np.int64), k - 1)).astype(np.int64)
        return Intervals(bp, seg, opi)

    def arrays(self) -> ModalArrays:
        """The arrays the compiled integrator takes, with the modal grip forcing W_h = W[:, n:] G_h."""
        Wh = (self.Wr[:, :, self.n:] + 1j * self.Wi[:, :, self.n:]) @ self.Gh
        return ModalArrays(lam=self.lam, VrT=self.VrT, ViT=self.ViT, Wr=self.Wr, Wi=self.Wi, J=self.J, wgt=self.wgt,
                           Gh=self.Gh, WhR=np.ascontiguousarray(Wh.real), WhI=np.ascontiguousarray(Wh.imag))

    @property
    def n(self) -> int:
        """Number of DOFs."""
        return self.J.shape[1]


COND_MAX = 1e10
"""Largest condition number of an operator's eigenvector matrix V that the integrator accepts.

The integrator changes coordinates, z = W y and y = V z, at every stage; rounding in these products is
about cond(V) times the unit roundoff relative to |y|, so 1e10 keeps it near 2e-6 of the state,
three orders of magnitude below the default rtol, and unseen by the error estimate.
"""

_REGULARIZATION = (1e-6, 1e-4, 1e-2)
"""Relative changes of the damping columns tried when V is too ill-conditioned (see :func:`element_operators`)."""


class OperatorError(ValueError):
    """The linearization at rest cannot give exponential operators (not finite, a zero eigenvalue, or
    eigenvectors too ill-conditioned)."""


def _diagonalize(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Eigen-decomposition A = V diag(lam) W, reduced to one eigenvalue per conjugate pair.

    Parameters
    ----------
    A : ndarray, shape (m, m)
        Real matrix.

    Returns
    -------
    lam : ndarray, complex, shape (p,)
        The eigenvalues with Im > 0, then the real ones (Im = 0 exactly, as LAPACK returns them
        for a real matrix; a pair with a tiny imaginary part stays a pair).
    V : ndarray, complex, shape (m, p)
        Matching right eigenvectors (real for the real eigenvalues).
    W : ndarray, complex, shape (p, m)
        Matching rows of V^-1.
    cond : float
        Condition number of the full eigenvector matrix (inf when it is singular).
    """
    m = A.shape[0]
    try:
        lam, V = np.linalg.eig(A)
    except np.linalg.LinAlgError as exc:
        raise OperatorError(f"the eigenvalue solver failed: {exc}") from None
    cond = float(np.linalg.cond(V))
    if not cond <= 1e15:  # numerically singular: no inverse worth computing
        return lam, V, V.T, math.inf
    W = np.linalg.inv(V)
    pair = np.nonzero(lam.imag > 0)[0]
    real = np.nonzero(lam.imag == 0)[0]
    if 2 * len(pair) + len(real) != m:  # pragma: no cover - LAPACK returns exact conjugate pairs
        raise OperatorError("eigenvalues do not pair into conjugates")
    sel = np.concatenate([pair, real])
    Vs, Ws = V[:, sel], W[sel]
    lam_s = lam[sel].copy()
    lam_s[len(pair):] = lam_s[len(pair):].real
    # real eigenvalues: real eigenvectors (fix the arbitrary complex phase)
    for k in range(len(pair), len(sel)):
        ph = Vs[np.argmax(np.abs(Vs[:, k])), k]
        ph = ph / abs(ph)
        Vs[:, k] = (Vs[:, k] / ph).real
        Ws[k] = (Ws[k] * ph).real
    return lam_s, Vs, Ws, cond


def _element_operator(task: tuple[int, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """One operator of :func:`element_operators` from its linearization J (n, 2n) on cable element e.

    Returns (lam, V, W, J, cond) as :func:`_diagonalize`, J the (possibly regularized) linearization.
    """
    e, J = task
    n = J.shape[0]
    m = 2 * n
    if not np.isfinite(J).all():
        raise OperatorError(f"cable element {e}: the linearization at rest is not finite")
    A = np.zeros((m, m))
    A[:n, n:] = np.eye(n)
    A[n:] = J
    lam_s, Vs, Ws, cond = _diagonalize(A)
    J0 = J
    for s in _REGULARIZATION:
        if cond <= COND_MAX:
            break
        J = J0.copy()
        J[:, n:] *= 1.0 + s * np.linspace(1.0, 2.0, n)  # unequal factors also split equal DOF groups
        A[n:] = J
        lam_s, Vs, Ws, cond = _diagonalize(A)
    if not cond <= COND_MAX:
        raise OperatorError(f"cable element {e}: the eigenvectors of the linearization at rest are too "
                            f"ill-conditioned (condition number {cond:.3g} > {COND_MAX:g}: nearly equal "
                            f"eigenvalues, or DOFs of very different scales)")
    if np.any(lam_s == 0):  # the integrator divides by every eigenvalue
        raise OperatorError(f"cable element {e}: the linearization at rest has a zero eigenvalue "
                            f"(a mode without stiffness in floating point)")
    return lam_s, Vs, Ws, J, cond


def element_operators(equations, subdivisions: int = 4, eps: float = 1e-7) -> ModalOperators:
    """Linearize the transit equations at rest on every cable element and diagonalize.

    An overdamped mode gives two real eigenvalues in place of a conjugate pair, and the number of
    them may change from element to element (the hanger's attachment moves); every operator is padded
    to the same length p with inert entries (eigenvalue -1, weight 0, zero eigenvector rows): their
    modal coordinates start at zero, are driven by zero rows of W and enter y with weight 0, so they
    contribute exactly nothing, and their eigenvalue is nonzero because the integrator divides by it.

    Nearly equal eigenvalues (a critically damped mode) make the eigenvector matrix V ill-conditioned;
    for a double eigenvalue rounding keeps cond(V) near 1/sqrt(machine epsilon), about 1e8 (1.3e7 at the
    critical suspension damping of the default battery), within :data:`COND_MAX`, and the transit stays
    accurate. Beyond it (a triple eigenvalue, exactly equal modes) the operator is replaced by a nearby
    one whose damping column j is scaled by 1 + s (1 + j / (n - 1)), s the first of ``_REGULARIZATION``
    that brings cond(V) below :data:`COND_MAX`: the integrator is consistent with any linear operator
    whose acceleration rows the remainder also uses (docs/model.md, "Equations and integrator"), so the
    difference only moves into the remainder.

    Parameters
    ----------
    equations : rollerbattery.model.transit_equations.TransitEquations
        The equations whose reference operators are wanted.
    subdivisions : int
        Operators per cable element, linearized at the midpoints of equal sub-intervals of the
        grip's passage: the hanger's attachment moves along the element, and an operator
        closer in time leaves a smaller remainder (longer steps).
    eps : float
        Central-difference increment (nondimensional displacement and velocity).

    Returns
    -------
    ModalOperators
        Operator ``e * subdivisions + j`` belongs to sub-interval j of element e.

    Raises
    ------
    OperatorError
        A linearization cannot be evaluated, is not finite, has a zero eigenvalue, or no scaling makes its
        eigenvector matrix well conditioned.
    """
    n = equations.system.n
    m = 2 * n
    nt = equations.node_times
    ne = len(nt) - 1
    lams, Vrs, Vis, Wrs, Wis, Js, wgts, conds = [], [], [], [], [], [], [], []
    kernels = equations.kernels
    work = equations.work()
    if subdivisions < 1:
        raise ValueError(f"subdivisions = {subdivisions}: must be >= 1")
    items = [(e, nt[e] + (j + 0.5) * (nt[e + 1] - nt[e]) / subdivisions)
             for e in range(ne) for j in range(subdivisions)]
    jacobians = []
    for e, t in items:  # the compiled kernel shares ``work``: one at a time
        J = np.zeros((n, m))
        try:
            kernels.transit_jacobian(t, e, eps, equations.data, work, J)
        except ZeroDivisionError:  # e.g. a mass matrix singular in floating point
            raise OperatorError(f"cable element {e}: the model cannot be evaluated at rest "
                                f"(division by zero)") from None
        jacobians.append(J)
    tasks = [(e, J) for (e, _), J in zip(items, jacobians)]
    threads = min(len(tasks), os.cpu_count() or 1)
    if threads > 1:  # LAPACK releases the GIL: the decompositions run side by side, each exactly as alone
        with ThreadPoolExecutor(threads) as pool:
            done = list(pool.map(_element_operator, tasks))
    else:
        done = [_element_operator(task) for task in tasks]
    for lam_s, Vs, Ws, J, cond in done:
        npair = int(np.count_nonzero(lam_s.imag > 0))
        lams.append(lam_s)
        Vrs.append(np.ascontiguousarray(Vs.real.T))
        Vis.append(np.ascontiguousarray(Vs.imag.T))
        Wrs.append(np.ascontiguousarray(Ws.real))
        Wis.append(np.ascontiguousarray(Ws.imag))
        Js.append(J)
        wgts.append(np.concatenate([np.full(npair, 2.0), np.ones(len(lam_s) - npair)]))
        conds.append(cond)
    p = max(len(x) for x in lams)
    for k in range(len(lams)):
        pad = p - len(lams[k])
        if pad:
            lams[k] = np.concatenate([lams[k], np.full(pad, -1.0 + 0.0j)])
            wgts[k] = np.concatenate([wgts[k], np.zeros(pad)])
            for arrs in (Vrs, Vis, Wrs, Wis):
                arrs[k] = np.concatenate([arrs[k], np.zeros((pad, m))])
    try:
        Gh = equations.grip_influence()
    except ValueError as exc:  # not finite at rest
        raise OperatorError(str(exc)) from None
    return ModalOperators(subdivisions, np.array(lams), np.array(Vrs), np.array(Vis), np.array(Wrs), np.array(Wis),
                          np.array(Js), np.array(wgts), np.array(conds), Gh)
