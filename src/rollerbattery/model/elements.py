"""The mechanics, defined once: kinematics and energies of the nonlinear parts of the model.

Two *elements* carry every nonlinear and every configuration-dependent term of the model:

* ``battery``: the three balancer stages (absolute rotations theta_A1..A4, theta_B1, theta_B2,
  theta_C), the vertical translation v_C of hinge C (the beam tip), the seven absorbers
  delta_A1..delta_C (Eq. 3), the eight roller-cable contact springs acting on the cable nodes
  under the rollers, with the grip separations h_i(t) of Eq. 2 as time-varying inputs.
* ``vehicle``: the cabin pendulum with suspension (theta_cab, b) hanging from the grip point on
  the cable element it is on (nodes X_a, X_b, linear shape functions N_a(t), N_b(t) as inputs).

Each element is given as point masses at positions r(u, w) (2-vectors in the battery frame
(e1, e2)), a potential energy V(u, w) and a nonconservative generalized force Q(u, u'). The kinetic
energy T = 1/2 sum m |dr/dt|^2 and everything else (mass matrix, forces, linearization,
energy function, point accelerations, compiled code) is derived from this by
:mod:`rollerbattery.model.derive`. The linear continua (cable string, beam Galerkin modes) are
quadratic energies given as constant matrices in :mod:`rollerbattery.model.cable` and
:mod:`rollerbattery.model.beam`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

BATTERY_ANGLES = ("theta_A1", "theta_A2", "theta_A3", "theta_A4", "theta_B1", "theta_B2", "theta_C")
ABSORBER_DOFS = ("delta_A1", "delta_A2", "delta_A3", "delta_A4", "delta_B1", "delta_B2", "delta_C")
ROLLER_NODES = tuple(f"XP{i}" for i in range(1, 9))


@dataclass
class Element:
    """A symbolic element: point masses, potential energy and nonconservative forces.

    Attributes
    ----------
    coords : local generalized coordinates u (symbols)
    rates : their time derivatives u' (symbols, same order)
    inputs : prescribed time-varying inputs w(t); ``input_rates`` and ``input_accels`` are w', w''
    params : runtime parameters (symbols), passed as one flat vector
    masses : list of (mass expression, position 2-vector) pairs
    V : potential energy
    Q : nonconservative generalized force (column, one entry per coordinate)
    points : named output points (position 2-vectors)
    """

    name: str
    coords: list[sp.Symbol]
    rates: list[sp.Symbol]
    inputs: list[sp.Symbol]
    input_rates: list[sp.Symbol]
    input_accels: list[sp.Symbol]
    params: list[sp.Symbol]
    masses: list[tuple[sp.Expr, sp.Matrix]]
    V: sp.Expr
    Q: sp.Matrix
    points: dict[str, sp.Matrix] = field(default_factory=dict)


def _R(th: sp.Expr) -> sp.Matrix:
    return sp.Matrix([[sp.cos(th), -sp.sin(th)], [sp.sin(th), sp.cos(th)]])


def _syms(names: str | tuple[str, ...] | list[str]) -> list[sp.Symbol]:
    if isinstance(names, str):
        names = names.split()
    return [sp.Symbol(n, real=True) for n in names]


BATTERY_PARAMS = (
    "a1 a2 a3 d1 d2 d3 phi K "
    "mS1 mS2 mS3 mS4 mS5 mS6 mS7 mS8 mA mB mC "
    + " ".join(f"m_{n} k_{n} c_{n} xik_{n} xid_{n} x_{n}" for n in ("A1", "A2", "A3", "A4", "B1", "B2", "C"))
).split()


def battery() -> Element:
    """The roller battery with its absorbers and contact springs (local coordinates: 23)."""
    th = _syms(BATTERY_ANGLES)
    vC = sp.Symbol("v_C", real=True)
    de = _syms(ABSORBER_DOFS)
    X = _syms(ROLLER_NODES)
    u = th + [vC] + de + X
    ud = _syms([f"{s.name}_d" for s in u])
    h = _syms([f"h{i}" for i in range(1, 9)])
    hd = _syms([f"h{i}_d" for i in range(1, 9)])
    hdd = _syms([f"h{i}_dd" for i in range(1, 9)])
    P = dict(zip(BATTERY_PARAMS, _syms(BATTERY_PARAMS)))
    a1, a2, a3, d1, d2, d3, phi, K = (P[k] for k in "a1 a2 a3 d1 d2 d3 phi K".split())
    thA, thB, thC = th[:4], th[4:6], th[6]

    e2 = sp.Matrix([0, 1])
    evert = sp.Matrix([sp.sin(phi), sp.cos(phi)])  # vertical e2^0 in (e1, e2) components
    rC = vC * evert
    rB = [rC + _R(thC) * sp.Matrix([s * a1, -d1]) for s in (-1, 1)]
    parent_B = (0, 0, 1, 1)
    rA = [rB[parent_B[j]] + _R(thB[parent_B[j]]) * sp.Matrix([s * a2, -d2]) for j, s in enumerate((-1, 1, -1, 1))]
    rS = [rA[i // 2] + _R(thA[i // 2]) * sp.Matrix([s * a3, -d3]) for i, s in enumerate((-1, 1) * 4)]
    rS0 = [r.subs({q: 0 for q in u}) for r in rS]

    # absorber masses (Eq. 3): A_j along the parent stage-2 normal, B_k along the stage-1 normal, C vertical
    r_abs = [rA[j] + de[j] * _R(thB[parent_B[j]]) * e2 for j in range(4)]
    r_abs += [rB[k] + de[4 + k] * _R(thC) * e2 for k in range(2)]
    r_abs += [(vC + de[6]) * evert]

    masses: list[tuple[sp.Expr, sp.Matrix]] = []
    masses += [(P[f"mS{i + 1}"], rS[i]) for i in range(8)]
    masses += [(P["mA"], r) for r in rA]
    masses += [(P["mB"], r) for r in rB]
    masses += [(P["mC"], rC)]
    names = ("A1", "A2", "A3", "A4", "B1", "B2", "C")
    masses += [(P[f"m_{n}"], r) for n, r in zip(names, r_abs)]

    # fictitious contact springs: roller normal displacement - cable node - grip separation
    V = sp.Rational(1, 2) * K * sum(((e2.T * (rS[i] - rS0[i]))[0] - X[i] - h[i]) ** 2 for i in range(8))
    Q = sp.zeros(len(u), 1)
    for j, n in enumerate(names):
        k, c, xk, xd, x = (P[f"{p}_{n}"] for p in ("k", "c", "xik", "xid", "x"))
        g = sp.exp(-de[j] ** 2 / x**2)
        V += sp.Rational(1, 2) * k * (de[j] ** 2 + xk * x**2 * g)  # Eq. 6
        Q[u.index(de[j])] = -c * (1 - xd * g) * ud[u.index(de[j])]  # Eq. 7

    points = {f"P{i + 1}": rS[i] for i in range(8)}
    points.update({f"A{j + 1}": rA[j] for j in range(4)})
    points.update({"B1": rB[0], "B2": rB[1], "C": rC})
    points.update({f"abs_{n}": r for n, r in zip(names, r_abs)})
    return Element("battery", u, ud, h, hd, hdd, [P[k] for k in BATTERY_PARAMS], masses, V, Q, points)


VEHICLE_PARAMS = ("phi", "m_cab", "L_cab", "k_b", "g")


def vehicle() -> Element:
    """The cabin pendulum on the cable element (X_a, X_b) it is on (local coordinates: 4).

    Inputs: the shape-function values N_a(t), N_b(t) at the grip and the grip abscissa x_T(t).
    """
    Xa, Xb, th, b = u = _syms("Xa Xb theta_cab b")
    ud = _syms("Xa_d Xb_d theta_cab_d b_d")
    w = _syms("Na Nb xT")
    wd = _syms("Na_d Nb_d xT_d")
    wdd = _syms("Na_dd Nb_dd xT_dd")
    P = dict(zip(VEHICLE_PARAMS, _syms(VEHICLE_PARAMS)))
    phi, m, L, kb, g = (P[k] for k in VEHICLE_PARAMS)
    Na, Nb, xT = w
    e1, e2 = sp.Matrix([1, 0]), sp.Matrix([0, 1])
    evert = sp.Matrix([sp.sin(phi), sp.cos(phi)])
    ehor = sp.Matrix([sp.cos(phi), -sp.sin(phi)])
    n = sp.sin(th) * ehor - sp.cos(th) * evert  # along the hanger, downwards
    rT = xT * e1 + (Na * Xa + Nb * Xb) * e2
    rcab = rT + (L + b) * n
    V = sp.Rational(1, 2) * kb * b**2 - m * g * (L + b) * sp.cos(th)
    Q = sp.zeros(4, 1)  # vehicle damping is part of the diagonal structural damping
    return Element("vehicle", u, ud, w, wd, wdd, [P[k] for k in VEHICLE_PARAMS], [(m, rcab)], V, Q,
                   {"grip": rT, "cabin": rcab})


ELEMENTS = {"battery": battery, "vehicle": vehicle}
