"""Named contracts of the compiled kernels and the one status enumeration of the transit."""

import inspect
import re

import numpy as np
import pytest

from rollerbattery.model import contracts
from rollerbattery.model.contracts import ContactData, Intervals, ModalArrays, StepControl, TransitData, TransitWork
from rollerbattery.model.system import System
from rollerbattery.model.transit_equations import TransitEquations
from rollerbattery.transit.prepare import prepare
from rollerbattery.transit.solver import Solver
from rollerbattery.transit.status import TransitStatus

CONTRACTS = (TransitData, TransitWork, ModalArrays, StepControl, Intervals, ContactData)


def test_every_contract_is_exported():
    assert set(contracts.__all__) == {c.__name__ for c in CONTRACTS} | {"MAX_CONTACT_EVENTS"}


@pytest.mark.parametrize("cls", CONTRACTS, ids=lambda c: c.__name__)
def test_every_field_is_documented(cls):
    """Each field has its own numpydoc entry ``name : type, shape ...`` with a description below it."""
    doc = inspect.cleandoc(cls.__doc__)
    assert "\nAttributes\n----------\n" in doc
    for name in cls._fields:
        m = re.search(rf"^{re.escape(name)} : (.+)\n    \S", doc, flags=re.MULTILINE)
        assert m, f"{cls.__name__}.{name} is not documented"
    entries = re.findall(r"^(\w+) : ", doc, flags=re.MULTILINE)
    assert entries == list(cls._fields)  # in the order of the fields, none left over


def test_equations_hand_the_kernels_named_tuples(params):
    eq = TransitEquations(System(params, vehicle=True))
    assert type(eq.data) is TransitData
    n = eq.system.n
    assert eq.data.arrival.shape == (8,) and np.array_equal(eq.data.arrival, eq.grip.arrival)
    assert eq.data.D.shape == (n,) and eq.data.K_ptr.shape == (n + 1,)
    assert eq.data.A_idx is eq.system.A_idx and eq.data.p_battery is eq.system.p_battery
    work = eq.work()
    assert type(work) is TransitWork
    assert work.h.shape == (8,) and work.F.shape == (n,) and work.Mb.shape == (len(eq.bset),) * 2
    assert eq.point_names == tuple(eq.kernels.BATTERY_POINTS)


@pytest.mark.parametrize("method", ["etd4", "bs3"])
def test_prepared_transit_hands_the_integrator_named_tuples(params, method):
    prep = prepare(params.with_absorbers("none"), solver=Solver(method=method))
    iv = prep.intervals
    assert type(iv) is Intervals and iv.breakpoints.shape == (iv.seg.shape[0] + 1,) == (iv.opi.shape[0] + 1,)
    if method == "etd4":
        ops = prep.arrays
        assert type(ops) is ModalArrays
        assert ops.lam.shape[0] == ops.Wr.shape[0] == ops.WhR.shape[0] and int(iv.opi.max()) < ops.lam.shape[0]
    else:
        assert prep.arrays is None
    m = 2 * prep.system.n
    ctl = Solver(method=method).step_control(m)
    assert type(ctl) is StepControl and ctl.atol.shape == (m,)
    assert ctl.h_init == (1e-2 if method == "etd4" else 1e-3)


def test_status_values_are_the_kernel_codes():
    """The compiled integrators return 0-3 and 6; the batch and the operators add 4 and 5, the sweeps -1."""
    assert [int(s) for s in TransitStatus] == [0, 1, 2, 3, 4, 5, 6, -1]
    assert TransitStatus(0) is TransitStatus.SUCCESS and TransitStatus.SUCCESS.ok
    assert not any(s.ok for s in TransitStatus if s is not TransitStatus.SUCCESS)


def test_status_messages():
    assert TransitStatus.SUCCESS.message(12.5) == "success"
    assert TransitStatus.TOO_MANY_STEPS.message(15.59341) == "too many steps at t = 15.5934"
    assert TransitStatus.DIVERGED.message(float("nan")) == "diverged (non-finite or beyond ymax) at t = nan"
    assert TransitStatus.INVALID_PARAMETERS.message(detail="f_A1 = -1.0 outside (0.0, 100.0)") == \
        "invalid parameters: f_A1 = -1.0 outside (0.0, 100.0)"
    assert TransitStatus.NO_OPERATORS.message(detail="e; try bs3") == "no exponential operators: e; try bs3"
    assert TransitStatus.NOT_RUN.message() == "not run"


def test_kernels_unpack_the_contracts_in_field_order():
    """The hot kernels unpack ``data`` and ``work`` once (cheaper than field reads in numba): by the fields' names."""
    import ast
    from pathlib import Path

    import rollerbattery

    root = Path(rollerbattery.__file__).parent
    fields = {"data": TransitData._fields, "work": TransitWork._fields}
    unpacked = []
    for path in (root / "model" / "_kernels_template.py", root / "transit" / "_integrator_template.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if not (isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Tuple)):
                continue
            value, k = node.value, None
            if isinstance(value, ast.Subscript) and isinstance(value.slice, ast.Slice):  # work[:k]: the first k fields
                value, k = value.value, value.slice.upper.value
            if isinstance(value, ast.Name) and value.id in fields:
                names = tuple(e.id for e in node.targets[0].elts)
                assert names == fields[value.id][:k], f"{path.name}:{node.lineno}"
                unpacked.append(value.id)
    assert unpacked.count("data") >= 2 and unpacked.count("work") >= 1  # accel_given_h, transit_points


HOT_KERNELS = ("accel_given_h", "transit_accel", "transit_accel_closed", "transit_points_into", "battery_eval",
               "vehicle_eval", "battery_points", "_cholesky_factor", "_cholesky_substitute", "_solve_mass")
HOT_STEPS = ("_remainder", "_to_phys", "_phi_tables", "_grip_forcing", "_dense_output", "_dense_accel",
             "_member_metrics", "_step", "_dense_state", "_sample_state", "_slow_series")


def test_the_hot_path_is_compiled_without_reference_counting():
    """The kernels that run at every evaluation or sample are compiled with ``_nrt=False``.

    With numba's reference counting, each array argument of a call is an atomic increment and decrement
    (and a cache line shared by the threads of a batch); docs/benchmarks.md gives what removing them saved.
    """
    from rollerbattery.model.derive import generated
    from rollerbattery.model.grip import separation
    from rollerbattery.transit.integrator import compiled

    gen, integ = generated(None), compiled(None)
    for mod, names in ((gen, HOT_KERNELS), (integ, HOT_STEPS)):
        for name in names:
            assert getattr(mod, name).targetoptions.get("_nrt") is False, name
    assert separation.targetoptions.get("_nrt") is False
    assert gen.transit_points.targetoptions.get("_nrt", True) is not False  # allocates its scratch


BILATERAL_COMPILE = """
import numpy as np
from rollerbattery.model.derive import generated
from rollerbattery.parameters import Parameters
from rollerbattery.transit.integrator import compiled
from rollerbattery.transit.prepare import prepare

gen = generated(None)
prep = prepare(Parameters().with_absorbers("none"), 0.025)  # the operators: the Jacobian at rest
eq, ops = prep.equations, prep.arrays
n = prep.system.n
y, acc, r = np.zeros(2 * n), np.empty(n), np.empty(n)
out = np.empty(ops.lam.shape[1], dtype=np.complex128)
compiled(None)._remainder(0.0, 0, y, n, ops.Wr[0], ops.Wi[0], ops.J[0], ops.Gh, eq.data, eq.work(), acc, r, out, None)
print(len(gen._open_contacts.overloads))
eq.kernels.transit_accel(0.0, 0, y[:n], y[n:], acc, eq.data, eq.work())  # the control: the full q'' compiles it
print(len(gen._open_contacts.overloads))
"""


def test_a_bilateral_transit_does_not_compile_the_open_contacts(tmp_path):
    """The Jacobian at rest and the bilateral remainder (events None) compile the closed contact's q'' only: in a
    fresh cache, the open contacts' function has no compiled version after them, and has one once the full q''
    (the unilateral one's) is compiled."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, ROLLERBATTERY_CACHE=str(tmp_path), NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    p = subprocess.run([sys.executable, "-c", BILATERAL_COMPILE], env=env, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.split() == ["0", "1"]
