"""Linear operators of the exponential integrator: one per cable element under the grip.

For each element e the transit equations are linearized at rest (finite differences of the
compiled accelerations, so the operator comes from the one model definition like everything
else) and diagonalized, A_e = V diag(lam) W. The integrator only needs *some* A_e: the scheme
is consistent for any matrix, and the closer A_e is to the true Jacobian the larger the steps.
A reference parameter set (e.g. the centre of a design's search box) can therefore serve a
whole population of absorber designs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ModalOperators", "element_operators"]


@dataclass(frozen=True)
class ModalOperators:
    """Diagonalized linear operators A_e = V diag(lam) W of the cable elements.

    Attributes
    ----------
    subdivisions : int
        Operators per cable element (operator ``e * subdivisions + j``: sub-interval j of e).
    lam : ndarray, complex, shape (n_operators, p)
        One eigenvalue per conjugate pair (Im > 0) and every real eigenvalue.
    VrT, ViT : ndarray, shape (n_operators, p, 2n)
        Real and imaginary parts of the matching right eigenvectors (transposed: one per row).
    Wr, Wi : ndarray, shape (n_operators, p, 2n)
        Real and imaginary parts of the matching rows of V^-1.
    J : ndarray, shape (n_operators, n, 2n)
        Acceleration rows of A_e.
    wgt : ndarray, shape (n_operators, p)
        2 for a conjugate pair, 1 for a real eigenvalue.
    cond : ndarray, shape (n_operators,)
        Condition numbers of the eigenvector matrices.
    Gh : ndarray, shape (n, 8)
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

    def intervals(self, equations) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Breakpoints refined by the sub-intervals, with the element and operator of each interval.

        Parameters
        ----------
        equations : rollerbattery.model.transit_equations.TransitEquations
            The equations the operators were built for.

        Returns
        -------
        breakpoints : ndarray
        seg : ndarray of int, cable element per interval
        opi : ndarray of int, operator per interval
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
        return bp, seg, opi

    def arrays(self) -> tuple:
        """The arrays in the order the compiled integrator takes them."""
        Wh = (self.Wr[:, :, self.n:] + 1j * self.Wi[:, :, self.n:]) @ self.Gh
        return (self.lam, self.VrT, self.ViT, self.Wr, self.Wi, self.J, self.wgt, self.Gh,
                np.ascontiguousarray(Wh.real), np.ascontiguousarray(Wh.imag))

    @property
    def n(self) -> int:
        """Number of DOFs."""
        return self.J.shape[1]


def element_operators(equations, subdivisions: int = 4, eps: float = 1e-7) -> ModalOperators:
    """Linearize the transit equations at rest on every cable element and diagonalize.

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
    """
    n = equations.system.n
    m = 2 * n
    nt = equations.node_times
    ne = len(nt) - 1
    lams, Vrs, Vis, Wrs, Wis, Js, wgts, conds = [], [], [], [], [], [], [], []
    gen = equations._gen
    work = equations.work()
    if subdivisions < 1:
        raise ValueError(f"subdivisions = {subdivisions}: must be >= 1")
    items = [(e, nt[e] + (j + 0.5) * (nt[e + 1] - nt[e]) / subdivisions) for e in range(ne) for j in range(subdivisions)]
    for e, t in items:
        J = np.zeros((n, m))
        gen.transit_jacobian(t, e, eps, equations.data, work, J)
        A = np.zeros((m, m))
        A[:n, n:] = np.eye(n)
        A[n:] = J
        lam, V = np.linalg.eig(A)
        W = np.linalg.inv(V)
        tol = 1e-9 * max(1.0, np.abs(lam).max())
        keep = np.nonzero(lam.imag > tol)[0]
        real = np.nonzero(np.abs(lam.imag) <= tol)[0]
        if 2 * len(keep) + len(real) != m:
            raise RuntimeError(f"element {e}: eigenvalues do not pair into conjugates")
        sel = np.concatenate([keep, real])
        wgt = np.concatenate([np.full(len(keep), 2.0), np.ones(len(real))])
        Vs, Ws = V[:, sel], W[sel]
        lam_s = lam[sel].copy()
        lam_s[len(keep):] = lam_s[len(keep):].real
        # real eigenvalues: real eigenvectors (fix the arbitrary complex phase)
        for k in range(len(keep), len(sel)):
            ph = Vs[np.argmax(np.abs(Vs[:, k])), k]
            ph = ph / abs(ph)
            Vs[:, k] = (Vs[:, k] / ph).real
            Ws[k] = (Ws[k] * ph).real
        lams.append(lam_s)
        Vrs.append(np.ascontiguousarray(Vs.real.T))
        Vis.append(np.ascontiguousarray(Vs.imag.T))
        Wrs.append(np.ascontiguousarray(Ws.real))
        Wis.append(np.ascontiguousarray(Ws.imag))
        Js.append(J)
        wgts.append(wgt)
        conds.append(np.linalg.cond(V))
    p = {len(x) for x in lams}
    if len(p) != 1:
        raise RuntimeError("elements differ in the number of real eigenvalues; cannot stack operators")
    return ModalOperators(subdivisions, np.array(lams), np.array(Vrs), np.array(Vis), np.array(Wrs), np.array(Wis),
                          np.array(Js), np.array(wgts), np.array(conds), equations.grip_influence())
