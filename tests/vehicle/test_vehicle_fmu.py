"""Tier 3: the built vehicle FMU under fmpy against independent solve_ivp references.

The references are written by hand in scalar float arithmetic (the bump too): solve_ivp
calls their right-hand sides tens of thousands of times, and on four-element arrays
numpy's per-call overhead is what a reference costs.
"""

import hashlib
import importlib.util
import inspect
import math
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp
from vehicle_fmu_runner import FmuInstance, run_fmu

from vehicle_fmu.build import build_vehicle_fmu
from vehicle_fmu.spec.vehicle import load_vehicle

pytestmark = pytest.mark.integration

G = 9.81
QC = dict(body_mass=400.0, wheel_mass=40.0, suspension_stiffness=2.0e4, tyre_stiffness=2.0e5,
          suspension_damping=1500.0, tyre_damping=100.0)
V, BUMP_START, BUMP_LENGTH, BUMP_HEIGHT = 10.0, 5.0, 2.0, 0.03
T_END = 2.0
#: The references' largest step, s: a tenth of the shortest bump crossing here (2 m at 40 m/s),
#: so that no step passes over a bump the vehicle rests before; their accuracy is rtol's.
MAX_STEP = 5e-3


def bump(s, start=BUMP_START, length=BUMP_LENGTH, height=BUMP_HEIGHT):
    """Height, slope and curvature of the cosine bump at the path coordinate s (written
    independently)."""
    if not start <= s <= start + length:
        return 0.0, 0.0, 0.0
    k = 2 * math.pi / length
    ph = k * (s - start)
    return height / 2 * (1 - math.cos(ph)), height / 2 * k * math.sin(ph), height / 2 * k * k * math.cos(ph)


def bump_inputs(offsets, speed, bump_args):
    """``inputs(t)`` of run_fmu: the bump as the elastic input under contacts at ``offsets``."""
    def inputs(t):
        out = {}
        for k, off in enumerate(offsets, start=1):
            r, dr, ddr = bump(speed * t - off, *bump_args)
            out.update({f"contact[{k}].uz": r, f"contact[{k}].duz": dr * speed,
                        f"contact[{k}].dduz": ddr * speed ** 2})
        return out
    return inputs


def qc_bump_reference(t_eval):
    return quarter_car_reference(QC, 0.0, V, bump, float(t_eval[-1]), t_eval)


def quarter_car_reference(p, start, speed, road, t_end, t_eval, events=None):
    """Quarter car from its free-body diagrams, coordinates from static equilibrium."""
    mb, mw, ks, kt, cs, ct = (p[k] for k in ("body_mass", "wheel_mass", "suspension_stiffness", "tyre_stiffness",
                                              "suspension_damping", "tyre_damping"))
    Fs0, Ft0 = mb * G, (mb + mw) * G

    def tyre(t, y):
        r, dr, _ = road(start + speed * t)
        gap = Ft0 / kt + r - y[1]
        return (max(0.0, kt * gap + ct * (dr * speed - y[3])) if gap > 0 else 0.0), gap

    def rhs(t, y):
        y = y.tolist()
        zb, zw, vb, vw = y
        Fs = Fs0 + ks * (zw - zb) + cs * (vw - vb)
        Ft, _ = tyre(t, y)
        return [vb, vw, (Fs - mb * G) / mb, (Ft - Fs - mw * G) / mw]

    sol = solve_ivp(rhs, (0.0, t_end), [0.0, 0.0, 0.0, 0.0], method="DOP853", rtol=1e-10, atol=1e-13,
                    t_eval=t_eval, max_step=MAX_STEP, events=events and [lambda t, y: tyre(t, y)[1]])
    F = np.array([tyre(t, y)[0] for t, y in zip(sol.t, sol.y.T)])
    return sol, F


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("vehicle_fmus")
    specs = {
        "qc_bump": dict(type="quarter_car", speed=V, start=0.0, **QC,
                        irregularity={"type": "cosine_bump", "start": BUMP_START, "length": BUMP_LENGTH,
                                      "height": BUMP_HEIGHT}),
        "qc_flat": dict(type="quarter_car", speed=V, start=0.0, **QC),
        "qc_lift": dict(type="quarter_car", speed=15.0, start=0.0, **dict(QC, tyre_damping=0.0),
                        irregularity={"type": "cosine_bump", "start": 3.0, "length": 1.0, "height": 0.08}),
        "half_bump": dict(type="half_car", speed=V, start=0.0, body_mass=1200.0, pitch_inertia=1800.0,
                          wheelbase=2.6, cg_offset=1.1, wheel_mass=[40.0, 35.0], suspension_stiffness=[2.2e4, 2.0e4],
                          tyre_stiffness=[2.0e5, 1.9e5], suspension_damping=[1500.0, 1400.0], tyre_damping=0.0,
                          irregularity={"type": "cosine_bump", "start": BUMP_START, "length": BUMP_LENGTH,
                                        "height": BUMP_HEIGHT}),
        "rail_bump": dict(type="rail_car", preset="ice3", speed=40.0, start=0.0,
                          irregularity={"type": "cosine_bump", "start": 2.0, "length": 2.0, "height": 0.002}),
        "rail_flat": dict(type="rail_car", preset="ice3", speed=40.0, start=0.0),
        "rail_rigid_bump": dict(type="rail_car", preset="ice3", contact="rigid", speed=30.0, start=0.0,
                                irregularity={"type": "cosine_bump", "start": 2.0, "length": 3.0, "height": 0.002}),
        "rail_rigid_flat": dict(type="rail_car", preset="ice3", contact="rigid", speed=30.0, start=0.0),
    }
    out = {}
    for name, table in specs.items():
        spec = load_vehicle(table)
        out[name] = (spec, build_vehicle_fmu(spec, d / f"{name}.fmu"))
    return out


_REFERENCES = {}


def reference(fn, t, *args):
    """``fn(t_grid, *args) -> (sol, forces)`` solved once per arguments on a 1 ms grid
    (every exchange step here is a multiple of 1 ms), sampled at the times t."""
    key = (fn.__name__, round(float(t[-1]), 9)) + args
    if key not in _REFERENCES:
        grid = np.arange(int(round(t[-1] / 1e-3)) + 1) * 1e-3
        _REFERENCES[key] = fn(grid, *args)
    sol, forces = _REFERENCES[key]
    idx = np.rint(np.asarray(t) / 1e-3).astype(int)
    return sol.y[:, idx], forces[idx]


def peaks_close(fmu_signal, ref_signal, rel=0.005, floor=0.05):
    """Maximum and minimum within ``rel`` of the reference's, each relative to itself
    but at least to ``floor`` times the largest magnitude (a tiny overshoot is judged
    against the response it belongs to)."""
    for agg in (np.max, np.min):
        a, b = agg(fmu_signal), agg(ref_signal)
        scale = np.abs(ref_signal).max()
        assert abs(a - b) <= rel * max(abs(b), floor * scale), (agg.__name__, a, b)


def model_description_text(path):
    """The FMU's file names and modelDescription.xml without what two builds of the same
    ports differ in (guid, build time): all that fmpy's validator reads."""
    with zipfile.ZipFile(path) as z:
        xml = z.read("modelDescription.xml").decode()
        names = sorted(z.namelist())
    return names, re.sub(r'\s(guid|generationDateAndTime)="[^"]*"', "", xml)


def test_validator_has_no_findings(fmus):
    # a flat road and a bump give the same ports: each *_flat FMU is checked to carry its
    # *_bump twin's model description, and the validator runs on one of the two
    twins = {"qc_flat": "qc_bump", "rail_flat": "rail_bump", "rail_rigid_flat": "rail_rigid_bump"}
    for flat, bumped in twins.items():
        assert model_description_text(fmus[flat][1]) == model_description_text(fmus[bumped][1]), flat
    for name, (_, path) in fmus.items():
        if name not in twins:
            assert validate_fmu(str(path)) == [], name


def test_model_description_ports(fmus):
    spec, path = fmus["half_bump"]
    inst = FmuInstance(path)
    v = inst.vars
    for k in (1, 2):
        for what, unit, caus in (("s", "m", "output"), ("v", "m/s", "output"), ("Fz", "N", "output"),
                                 ("uz", "m", "input"), ("duz", "m/s", "input"), ("dduz", "m/s2", "input")):
            var = v[f"contact[{k}].{what}"]
            assert (var.causality, var.unit) == (caus, unit)
        assert v[f"contact[{k}].lifted"].type == "Boolean"
    for p in ("speed", "start", "acceleration", "irregularity.seed"):
        assert (v[p].causality, v[p].variability) == ("parameter", "fixed")
    for name in ("body.az", "body.pitch_acc", "wheel[1].az", "suspension[2].F", "contact[2].wheel_load"):
        assert v[name].causality == "output"
    inst.free()


@pytest.mark.parametrize("h", [1e-3, 5e-3])
def test_quarter_car_bump_road_profile(fmus, h):
    _, path = fmus["qc_bump"]
    out = ["body.z", "wheel[1].z", "contact[1].Fz", "body.az"]
    res = run_fmu(path, h, T_END, out)
    y, F = reference(qc_bump_reference, res["time"])
    peaks_close(res["body.z"], y[0])
    peaks_close(res["wheel[1].z"], y[1])
    peaks_close(-res["contact[1].Fz"], F)


@pytest.mark.parametrize("h", [1e-3, 5e-3])
def test_quarter_car_bump_through_elastic_inputs(fmus, h):
    _, path = fmus["qc_flat"]

    inputs = bump_inputs((0.0,), V, (BUMP_START, BUMP_LENGTH, BUMP_HEIGHT))
    res = run_fmu(path, h, T_END, ["body.z", "wheel[1].z", "contact[1].Fz"], inputs=inputs)
    y, F = reference(qc_bump_reference, res["time"])
    peaks_close(res["body.z"], y[0])
    peaks_close(res["wheel[1].z"], y[1])
    peaks_close(-res["contact[1].Fz"], F)


def half_car_reference(t_eval):
    """Half car by hand: q = [z, theta (nose down +), zf, zr], from static equilibrium."""
    mb, I, wb, a = 1200.0, 1800.0, 2.6, 1.1
    b = wb - a
    mw, ks, cs, kt = (40.0, 35.0), (2.2e4, 2.0e4), (1500.0, 1400.0), (2.0e5, 1.9e5)   # front, rear
    Fs0 = (mb * G * b / wb, mb * G * a / wb)
    Ft0 = (Fs0[0] + mw[0] * G, Fs0[1] + mw[1] * G)
    arm, lag = (-a, b), (0.0, wb)  # body point over the axle: z + arm * theta; axle behind the front

    def parts(t, y):
        z, th, zf, zr, vz, vth, vf, vr = y
        Fs, Ft = [], []
        for i, (zw, vw) in enumerate(((zf, vf), (zr, vr))):
            Fs.append(Fs0[i] + ks[i] * (zw - (z + arm[i] * th)) + cs[i] * (vw - (vz + arm[i] * vth)))
            gap = Ft0[i] / kt[i] + bump(V * t - lag[i])[0] - zw
            Ft.append(kt[i] * gap if gap > 0 else 0.0)
        return Fs, Ft

    def rhs(t, y):
        y = y.tolist()
        Fs, Ft = parts(t, y)
        acc = [(Fs[0] + Fs[1] - mb * G) / mb, (arm[0] * Fs[0] + arm[1] * Fs[1]) / I,
               (Ft[0] - Fs[0] - mw[0] * G) / mw[0], (Ft[1] - Fs[1] - mw[1] * G) / mw[1]]
        return y[4:] + acc

    sol = solve_ivp(rhs, (0.0, t_eval[-1]), np.zeros(8), method="DOP853", rtol=1e-10, atol=1e-13, t_eval=t_eval,
                    max_step=MAX_STEP)
    Ft = np.array([parts(t, y)[1] for t, y in zip(sol.t, sol.y.T.tolist())])
    return sol, Ft


@pytest.mark.parametrize("h", [1e-3, 5e-3])
def test_half_car_bump(fmus, h):
    _, path = fmus["half_bump"]
    out = ["body.z", "body.pitch", "wheel[1].z", "wheel[2].z", "contact[1].Fz", "contact[2].Fz"]
    res = run_fmu(path, h, 2.0, out)
    y, Ft = reference(half_car_reference, res["time"])
    for j, name in enumerate(out[:4]):
        peaks_close(res[name], y[j])
    peaks_close(-res["contact[1].Fz"], Ft[:, 0])
    peaks_close(-res["contact[2].Fz"], Ft[:, 1])


#: ICE 3 coach (REFERENCES.md R5, planar): masses (kg), pitch inertias (kg m^2), primary and
#: secondary stiffness (N/m) and damping (N s/m), bogie centres +-l from the body cg and
#: wheelsets +-b from their bogie centre (m), wheelsets at these offsets behind the first.
MC, IC, MB, IB, MW = 47800.0, 1957888.0, 3500.0, 3500.0 * 2.5 ** 2 / 12, 1800.0
K1, C1, K2, C2 = 2.4e6, 2.0e4, 0.7e6, 4.0e4
L_BOGIE, B_WHEEL = 17.375 / 2, 2.5 / 2
COACH_OFFSETS = (0.0, 2.5, 17.375, 17.375 + 2.5)
F2 = MC / 2 * G                   # secondary spring static force per bogie
F1 = (F2 + MB * G) / 2            # primary per wheelset


def coach_body(q, v, S1):
    """Body and bogies of the coach, from static equilibrium: q = [zc, thc, zb1, thb1, zb2,
    thb2] (m, rad; pitch nose down +), v their rates; S1 the four primary forces
    (compression +). Returns the six accelerations."""
    zc, thc, zb1, thb1, zb2, thb2 = q
    vc, vthc, vb1, vthb1, vb2, vthb2 = v
    l, b = L_BOGIE, B_WHEEL
    S2f = F2 + K2 * (zb1 - (zc - l * thc)) + C2 * (vb1 - (vc - l * vthc))
    S2r = F2 + K2 * (zb2 - (zc + l * thc)) + C2 * (vb2 - (vc + l * vthc))
    return [(S2f + S2r - MC * G) / MC, l * (S2r - S2f) / IC,
            (S1[0] + S1[1] - S2f - MB * G) / MB, b * (S1[1] - S1[0]) / IB,
            (S1[2] + S1[3] - S2r - MB * G) / MB, b * (S1[3] - S1[2]) / IB]


def primary_ends(q, v):
    """Heights and rates of the bogie points over the four wheelsets (front bogie: 1, 2)."""
    _, _, zb1, thb1, zb2, thb2 = q
    _, _, vb1, vthb1, vb2, vthb2 = v
    b = B_WHEEL
    return ((zb1 - b * thb1, zb1 + b * thb1, zb2 - b * thb2, zb2 + b * thb2),
            (vb1 - b * vthb1, vb1 + b * vthb1, vb2 - b * vthb2, vb2 + b * vthb2))


def rail_reference(t_eval, speed=40.0, bump_args=(2.0, 2.0, 0.002)):
    """ICE 3 coach by hand with Hertz contact, from static equilibrium: q = [zc, thc, zb1,
    thb1, zb2, thb2, w1..w4]. DOP853 at rtol 1e-8, atol 1e-12: against rtol 1e-12, atol 1e-15
    the states and wheel forces of both bumps here move by at most 1.7e-7 of their largest
    magnitude (the peaks are held to 0.5 %), at 60 % of the right-hand sides of rtol 1e-10."""
    CH = 2 * (3.86e-8 * 0.46 ** -0.115) ** -1.5
    F0 = F1 + MW * G                        # wheel-rail
    d0 = (F0 / CH) ** (2 / 3)

    def forces(t, y):
        q, v = y[:10], y[10:]
        pz, pv = primary_ends(q[:6], v[:6])
        S1, FH = [], []
        for i in range(4):
            S1.append(F1 + K1 * (q[6 + i] - pz[i]) + C1 * (v[6 + i] - pv[i]))
            delta = d0 + bump(speed * t - COACH_OFFSETS[i], *bump_args)[0] - q[6 + i]
            FH.append(CH * delta ** 1.5 if delta > 0 else 0.0)
        return S1, FH

    def rhs(t, y):
        y = y.tolist()
        S1, FH = forces(t, y)
        acc = coach_body(y[:6], y[10:16], S1) + [(FH[i] - S1[i] - MW * G) / MW for i in range(4)]
        return y[10:] + acc

    sol = solve_ivp(rhs, (0.0, t_eval[-1]), np.zeros(20), method="DOP853", rtol=1e-8, atol=1e-12,
                    t_eval=t_eval, max_step=MAX_STEP)
    FH = np.array([forces(t, y)[1] for t, y in zip(sol.t, sol.y.T.tolist())])
    return sol, FH


#: The (speed, bump) of the Hertz tests, the grid of their references and the state rows they read
#: (body z and pitch, bogie 1 z, wheelsets 1 and 4 z): solved once by scripts/record_vehicle_references.py.
RAIL_CASES = ((40.0, (2.0, 2.0, 0.002)), (20.0, (2.0, 4.0, 0.002)))
RAIL_GRID = np.arange(1001) * 1e-3
RAIL_ROWS = (0, 1, 2, 6, 9)
RAIL_STORED = Path(__file__).with_name("data") / "rail_hertz_references.npz"
_RAIL_RECORDER = Path(__file__).resolve().parents[2] / "scripts" / "record_vehicle_references.py"


def rail_name(speed, bump_args) -> str:
    return f"v{speed:g}_bump" + "_".join(f"{a:g}" for a in bump_args)


def rail_inputs_digest(speed, bump_args) -> str:
    """SHA-256 of what rail_reference's solution is computed from: its code (and bump, coach_body,
    primary_ends), the constants, the case, the grid, the recorder and the SciPy and NumPy versions."""
    import scipy

    code = [inspect.getsource(f).encode() for f in (rail_reference, bump, coach_body, primary_ends)]
    data = repr((G, MC, IC, MB, IB, MW, K1, C1, K2, C2, L_BOGIE, B_WHEEL, COACH_OFFSETS, F2, F1, MAX_STEP, speed,
                 tuple(bump_args), RAIL_GRID.tolist(), RAIL_ROWS, scipy.__version__, np.__version__)).encode()
    return hashlib.sha256(b"\0".join([*code, data, _RAIL_RECORDER.read_bytes()])).hexdigest()


def _rail_recorder():
    spec = importlib.util.spec_from_file_location("record_vehicle_references", _RAIL_RECORDER)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def stored_rail(speed, bump_args, strict: bool = False):
    """(RAIL_ROWS of the state, wheel forces) of rail_reference: the stored solution where its inputs'
    digest matches; else (a changed reference, another SciPy) solved again, or with ``strict`` a failure."""
    name = rail_name(speed, bump_args)
    with np.load(RAIL_STORED) as z:
        if f"{name}.y" in z.files and str(z[f"{name}.inputs_sha256"]) == rail_inputs_digest(speed, bump_args):
            return z[f"{name}.y"], z[f"{name}.forces"]
    assert not strict, f"{RAIL_STORED.name} holds no {name} from these inputs: python scripts/{_RAIL_RECORDER.name}"
    return _rail_recorder().solve(speed, bump_args)


class _Stored:
    """A stored solution in the place of solve_ivp's: ``y`` holds the RAIL_ROWS, NaN elsewhere (a test
    reading another row fails its comparisons)."""

    def __init__(self, rows):
        self.y = np.full((20, rows.shape[1]), np.nan)
        self.y[list(RAIL_ROWS)] = rows


def stored_rail_reference(t_eval, speed, bump_args):
    """rail_reference from data/rail_hertz_references.npz (the tests' grid only)."""
    assert np.array_equal(t_eval, RAIL_GRID), "the stored references are on RAIL_GRID"
    rows, forces = stored_rail(speed, bump_args)
    return _Stored(rows), forces


@pytest.mark.slow
@pytest.mark.parametrize("speed,bump_args", RAIL_CASES)
def test_the_stored_rail_references_are_rail_reference(speed, bump_args):
    """data/rail_hertz_references.npz against rail_reference solved now (the default tests use the file):
    within 1e-6 of each series' largest magnitude (the solution's own accuracy is 1.7e-7 of it)."""
    rows, forces = _rail_recorder().solve(speed, bump_args)
    srows, sforces = stored_rail(speed, bump_args, strict=True)
    for a, b in [*zip(rows, srows), *zip(forces.T, sforces.T)]:
        assert np.abs(a - b).max() <= 1e-6 * np.abs(b).max()


@pytest.mark.parametrize("h", [1e-3, 5e-3])
def test_rail_car_hertz_bump(fmus, h):
    _, path = fmus["rail_bump"]
    out = ["body.z", "body.pitch", "bogie[1].z", "wheelset[1].z", "wheelset[4].z", "contact[1].Fz", "contact[4].Fz",
           "body.az"]
    res = run_fmu(path, h, 1.0, out)
    y, FH = reference(stored_rail_reference, res["time"], 40.0, (2.0, 2.0, 0.002))
    peaks_close(res["body.z"], y[0])
    peaks_close(res["body.pitch"], y[1])
    peaks_close(res["bogie[1].z"], y[2])
    peaks_close(res["wheelset[1].z"], y[6])
    peaks_close(res["wheelset[4].z"], y[9])
    peaks_close(-res["contact[1].Fz"], FH[:, 0])
    peaks_close(-res["contact[4].Fz"], FH[:, 3])


@pytest.mark.parametrize("h,speed,length,check_force", [(1e-3, 40.0, 2.0, True), (5e-3, 20.0, 4.0, False)])
def test_rail_car_hertz_bump_through_elastic_inputs(fmus, h, speed, length, check_force):
    """The elastic input is a new quadratic in every interval, so the surface jumps by
    O(h^3 d3uz/dt3) at each exchange; the Hertz contact (~3e9 N/m) turns such jumps
    into force spikes. At 5 ms the displacements still match within 0.5 %, the
    contact force does not (about 25 % on this bump): a documented limit."""
    spec, path = fmus["rail_flat"]
    inputs = bump_inputs(spec.model.contact_offsets, speed, (2.0, length, 0.002))
    out = ["body.z", "wheelset[1].z", "wheelset[4].z", "contact[1].Fz", "contact[4].Fz"]
    res = run_fmu(path, h, 1.0, out, parameters={"speed": speed}, inputs=inputs)
    y, FH = reference(stored_rail_reference, res["time"], speed, (2.0, length, 0.002))
    for name, ref in (("body.z", y[0]), ("wheelset[1].z", y[6]), ("wheelset[4].z", y[9])):
        peaks_close(res[name], ref, floor=1.0)
    if check_force:
        peaks_close(-res["contact[1].Fz"], FH[:, 0])
        peaks_close(-res["contact[4].Fz"], FH[:, 3])


def rigid_rail_reference(t_eval, speed, bump_args):
    """ICE 3 coach with the wheelsets on the rail (6 DOF) by hand, from static equilibrium:
    primary force S1 = F1 + k1 (r - z_b) + c1 (r' - z_b'), rail load S1 + m_w (g + r'')."""
    def forces(t, y):
        pz, pv = primary_ends(y[:6], y[6:])
        S1, load = [], []
        for i in range(4):
            r, dr, ddr = bump(speed * t - COACH_OFFSETS[i], *bump_args)
            S1.append(F1 + K1 * (r - pz[i]) + C1 * (dr * speed - pv[i]))
            load.append(S1[i] + MW * (G + ddr * speed ** 2))
        return S1, load

    def rhs(t, y):
        y = y.tolist()
        return y[6:] + coach_body(y[:6], y[6:], forces(t, y)[0])

    sol = solve_ivp(rhs, (0.0, t_eval[-1]), np.zeros(12), method="DOP853", rtol=1e-10, atol=1e-14,
                    t_eval=t_eval, max_step=MAX_STEP)
    load = np.array([forces(t, y)[1] for t, y in zip(sol.t, sol.y.T.tolist())])
    return sol, load


@pytest.mark.parametrize("h", [1e-3, 5e-3])
@pytest.mark.parametrize("via", ["profile", "inputs"])
def test_rigid_contact_rail_car_bump(fmus, h, via):
    speed, bump_args = 30.0, (2.0, 3.0, 0.002)
    spec, path = fmus["rail_rigid_bump" if via == "profile" else "rail_rigid_flat"]
    inputs = bump_inputs(spec.model.contact_offsets, speed, bump_args) if via == "inputs" else None
    out = ["body.z", "body.pitch", "bogie[1].z", "bogie[2].pitch", "contact[1].Fz", "contact[4].Fz"]
    res = run_fmu(path, h, 1.0, out, inputs=inputs)
    y, load = reference(rigid_rail_reference, res["time"], speed, bump_args)
    for name, j in (("body.z", 0), ("body.pitch", 1), ("bogie[1].z", 2), ("bogie[2].pitch", 5)):
        peaks_close(res[name], y[j], floor=1.0 if via == "inputs" else 0.05)
    peaks_close(-res["contact[1].Fz"], load[:, 0])
    peaks_close(-res["contact[4].Fz"], load[:, 3])


def crossings(t, g):
    """Linearly interpolated zero crossings of samples g(t)."""
    idx = np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]
    return t[idx] - g[idx] * (t[idx + 1] - t[idx]) / (g[idx + 1] - g[idx])


def test_lift_off_flight_time(fmus):
    spec, path = fmus["qc_lift"]
    p = dict(QC, tyre_damping=0.0)
    speed, h, t_end = 15.0, 1e-3, 1.0
    res = run_fmu(path, h, t_end, ["wheel[1].z", "contact[1].Fz", "contact[1].lifted", "contact[1].r"])
    lifted = res["contact[1].lifted"] > 0.5
    assert lifted.sum() > 20
    assert np.all(res["contact[1].Fz"][lifted] == 0.0)
    assert np.all(res["contact[1].Fz"][~lifted] < 0.0)

    def road(s):
        return bump(s, 3.0, 1.0, 0.08)

    sol, F = quarter_car_reference(p, 0.0, speed, road, t_end, res["time"], events=True)
    ev = np.sort(np.concatenate(sol.t_events))
    assert len(ev) >= 2 and len(ev) % 2 == 0
    flight_ref = np.sum(ev[1::2] - ev[0::2])
    gap = (p["body_mass"] + p["wheel_mass"]) * G / p["tyre_stiffness"] + res["contact[1].r"] - res["wheel[1].z"]
    cr = crossings(res["time"], gap)
    assert len(cr) == len(ev)
    flight = np.sum(cr[1::2] - cr[0::2])
    assert flight == pytest.approx(flight_ref, rel=0.01)


def test_state_rollback_is_exact(fmus):
    _, path = fmus["qc_bump"]
    inst = FmuInstance(path)
    f = inst.fmu
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    names = ["body.z", "wheel[1].z", "contact[1].Fz", "contact[1].s"]
    h = 2e-3
    for i in range(300):
        f.doStep(i * h, h)
    state = f.getFMUstate()
    blob = f.serializeFMUstate(state)
    at_save = inst.get(names)
    first = []
    for i in range(300, 400):
        f.doStep(i * h, h)
        first.append(inst.get(names))
    f.setFMUstate(state)
    second = []
    for i in range(300, 400):
        f.doStep(i * h, h)
        second.append(inst.get(names))
    assert np.array_equal(first, second)
    f.setFMUstate(f.deSerializeFMUstate(blob))
    assert np.array_equal(inst.get(names), at_save)
    f.doStep(300 * h, h)
    assert np.array_equal(inst.get(names), first[0])
    f.freeFMUstate(state)
    inst.free()


def test_parameters_speed_start_seed(tmp_path):
    spec = load_vehicle(dict(type="quarter_car", speed=10.0, **QC,
                             irregularity={"type": "iso8608", "class": "C", "seed": 4}))
    path = build_vehicle_fmu(spec, tmp_path)
    res = run_fmu(path, 1e-3, 0.5, ["contact[1].s", "contact[1].v", "contact[1].r"],
                  parameters={"speed": 20.0, "start": -3.0, "acceleration": 2.0, "irregularity.seed": 11})
    t = res["time"]
    assert res["contact[1].s"] == pytest.approx(-3.0 + 20.0 * t + t * t, abs=1e-12)
    assert res["contact[1].v"] == pytest.approx(20.0 + 2.0 * t, abs=1e-12)
    from vehicle_fmu.vehicle_kernels.irregularity.build import build_profile
    prof = build_profile(list(spec.irregularity), 11)
    assert res["contact[1].r"] == pytest.approx(prof.exact(res["contact[1].s"])[0], abs=1e-8)


def test_hslm_fmu_moving_forces(tmp_path):
    spec = load_vehicle(dict(type="hslm", train="A1", speed=83.0, start=10.0))
    path = build_vehicle_fmu(spec, tmp_path)
    # fmpy's validator (seconds on 50 contacts) runs on the same ports in tests/interop/test_compliance.py::
    # test_validator_finds_nothing[vehicle-hslm] (train A1 too; only start values differ)
    names = [f"contact[{k}].{w}" for k in (1, 5, 50) for w in ("s", "Fz")]
    res = run_fmu(path, 5e-3, 0.1, names)
    t = res["time"]
    assert res["contact[50].s"] == pytest.approx(10.0 - 397.525 + 83.0 * t, abs=1e-9)
    assert res["contact[5].s"] == pytest.approx(10.0 - 20.525 + 83.0 * t, abs=1e-9)
    assert np.all(res["contact[1].Fz"] == -170e3)


@pytest.mark.parametrize("table", [
    dict(type="tractor_semitrailer", tractor_mass=7000.0, tractor_pitch_inertia=2.0e4,
         tractor_axle_offsets=[0.0, 3.6], tractor_cg_offset=1.5, kingpin_offset=3.3, trailer_mass=28000.0,
         trailer_pitch_inertia=3.5e5, trailer_cg_offset=6.0, trailer_axle_offsets=[6.5, 7.8, 9.1],
         wheel_mass=800.0, suspension_stiffness=8e5, tyre_stiffness=3e6, suspension_damping=1e4),
    dict(type="train", preset="ice3", cars=2, car_spacing=25.675),
], ids=["tractor_semitrailer", "train"])
def test_fmu_rests_on_smooth_rigid_road(tmp_path, table):
    spec = load_vehicle(dict(table, speed=30.0, start=0.0))
    path = build_vehicle_fmu(spec, tmp_path)
    dofs = [n for n in spec.model.dof_names]
    res = run_fmu(path, 5e-3, 10.0, dofs + ["contact[1].Fz"])
    worst = max(np.abs(res[n]).max() for n in dofs)
    assert worst < 1e-9
    weight = spec.model.weight
    loads = run_fmu(path, 5e-3, 0.0, [f"contact[{k}].Fz" for k in range(1, spec.n_contacts + 1)])
    total = -sum(v[0] for k, v in loads.items() if k != "time")
    assert abs(total / weight - 1) < 1e-9


def test_tyre_patch_and_step_through_the_fmu(tmp_path):
    """A 2 cm step seen through a 0.3 m tyre patch: a linear ramp over the patch length."""
    spec = load_vehicle(dict(type="quarter_car", speed=10.0, start=0.0, **QC, patch_length=0.3,
                             irregularity={"type": "step", "position": 2.0, "height": 0.02}))
    path = build_vehicle_fmu(spec, tmp_path)
    res = run_fmu(path, 1e-3, 0.4, ["contact[1].s", "contact[1].r"])
    s = res["contact[1].s"]
    expected = 0.02 * np.clip((s - (2.0 - 0.15)) / 0.3, 0.0, 1.0)
    assert res["contact[1].r"] == pytest.approx(expected, abs=1e-15)
