"""A simply supported 3D frame beam written as NASTRAN OP4 (KGG, MGG) and BDF, for the tests.

Written here, independently of the importer: 12 x 12 Euler-Bernoulli frame elements
(axial, torsion, bending in x-z and x-y), consistent mass, assembled over the g-set
(six DOFs per grid, ascending grid id). Bending in x-z: w = T3 and R2 = -dw/dx
(right-handed rotation about y); in x-y: v = T2 and R3 = dv/dx.

Analytic frequencies (simply supported in both planes, pinned axially and in torsion
at x = 0, free at x = L): bending ``(n pi / L)^2 sqrt(EI / mu) / 2 pi``, axial and
torsion ``(2n - 1) / (4 L) sqrt(stiffness / inertia)``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.sparse as sp

L = 25.0
EIY = 4.8654e10          # vertical bending (x-z plane), N m^2
EIZ = 4.0 * EIY          # lateral bending (x-y plane)
MU = 18358.0             # kg/m
EA = 4.0e8 * MU          # axial stiffness: first axial mode at 200 Hz, above the bending ones used
RHO_J = 1.0e3            # polar mass moment per length, kg m
GJ = 4.0e8 * RHO_J       # torsion: first mode at 200 Hz


def hermite(EI: float, mu: float, le: float) -> tuple[np.ndarray, np.ndarray]:
    """Planar bending element (w1, dw/dx 1, w2, dw/dx 2)."""
    l = le
    k = EI / l**3 * np.array([[12, 6 * l, -12, 6 * l], [6 * l, 4 * l * l, -6 * l, 2 * l * l],
                              [-12, -6 * l, 12, -6 * l], [6 * l, 2 * l * l, -6 * l, 4 * l * l]])
    m = mu * l / 420 * np.array([[156, 22 * l, 54, -13 * l], [22 * l, 4 * l * l, 13 * l, -3 * l * l],
                                 [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l * l, -22 * l, 4 * l * l]])
    return k, m


def frame_element(le: float) -> tuple[np.ndarray, np.ndarray]:
    """12 x 12 element matrices over (T1..R3 of node 1, T1..R3 of node 2)."""
    K = np.zeros((12, 12))
    M = np.zeros((12, 12))
    bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
    bar_m = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
    for dof, stiff, inertia in ((0, EA, MU), (3, GJ, RHO_J)):
        ix = [dof, 6 + dof]
        K[np.ix_(ix, ix)] += stiff / le * bar
        M[np.ix_(ix, ix)] += inertia * le * bar_m
    kz, mz = hermite(EIY, MU, le)
    sz = np.diag([1.0, -1.0, 1.0, -1.0])            # (w, R2) with R2 = -dw/dx
    ix = [2, 4, 8, 10]
    K[np.ix_(ix, ix)] += sz @ kz @ sz
    M[np.ix_(ix, ix)] += sz @ mz @ sz
    ky, my = hermite(EIZ, MU, le)
    ix = [1, 5, 7, 11]
    K[np.ix_(ix, ix)] += ky
    M[np.ix_(ix, ix)] += my
    return K, M


def beam_matrices(n_el: int) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    n = 6 * (n_el + 1)
    ke, me = frame_element(L / n_el)
    rows, cols, kv, mv = [], [], [], []
    for e in range(n_el):
        idx = np.arange(6 * e, 6 * e + 12)
        r, c = np.meshgrid(idx, idx, indexing="ij")
        rows.append(r.ravel())
        cols.append(c.ravel())
        kv.append(ke.ravel())
        mv.append(me.ravel())
    r, c = np.concatenate(rows), np.concatenate(cols)
    K = sp.coo_matrix((np.concatenate(kv), (r, c)), shape=(n, n)).tocsr()
    M = sp.coo_matrix((np.concatenate(mv), (r, c)), shape=(n, n)).tocsr()
    return K, M


def analytic_frequencies(count: int) -> np.ndarray:
    n = np.arange(1, 40)
    f = [(k * np.pi / L) ** 2 * np.sqrt(ei / MU) / (2 * np.pi) for ei in (EIY, EIZ) for k in n]
    f += [(2 * k - 1) / (4 * L) * np.sqrt(s / i) for s, i in ((EA, MU), (GJ, RHO_J)) for k in n]
    return np.sort(np.array(f))[:count]


def _field(v) -> str:
    if isinstance(v, float):
        text = f"{v:.7g}"
        if "." not in text and "e" not in text:
            text += "."                          # a NASTRAN real needs its decimal point
        if len(text) > 8:
            raise ValueError(f"{v!r} does not fit an 8-character field")
        return f"{text:<8}"
    return f"{v:<8}"


def card(*fields) -> str:
    """A small-field card (continuations every eight data fields)."""
    head, rest = fields[0], list(fields[1:])
    lines = []
    while True:
        chunk, rest = rest[:8], rest[8:]
        lines.append(_field(head) + "".join(_field(f) for f in chunk))
        if not rest:
            break
        head = "+"
        lines[-1] += "+"
    return "\n".join(lines) + "\n"


def write_model(folder: Path, n_el: int = 100, length_unit: float = 1.0, mass_unit: float = 1.0,
                first_id: int = 101, kaa: bool = False) -> dict:
    """Write ``beam.op4`` and ``beam.bdf``; returns the grid ids and file paths.

    ``length_unit`` (m) and ``mass_unit`` (kg) write the model in other units (force
    unit their product: 1e-3 and 1e3 give mm-t-s). ``kaa`` writes KAA/MAA over the
    free DOFs instead of KGG/MGG.
    """
    from pyyeti.nastran import op4

    K, M = beam_matrices(n_el)
    ids = first_id + 10 * np.arange(n_el + 1)
    held = {(int(ids[0]), c) for c in (1, 2, 3, 4)} | {(int(ids[-1]), c) for c in (2, 3)}
    bdf = folder / "beam.bdf"
    with open(bdf, "w") as f:
        f.write("$ simply supported frame beam, written by tests/importers/nastran_beam.py\nBEGIN BULK\n")
        for i, g in enumerate(ids):
            f.write(card("GRID", int(g), "", float(L * i / n_el / length_unit), 0.0, 0.0))
        f.write(card("SPC1", 7, "1234", int(ids[0])))
        f.write(card("SPC1", 7, "23", int(ids[-1])))
        f.write("ENDDATA\n")
    # SI -> model units: K_m = D K D / (F L), M_m = D M D / (m L^2), D = diag(L translations, 1 rotations)
    force_unit = mass_unit * length_unit
    D = sp.diags(np.tile([length_unit] * 3 + [1.0] * 3, n_el + 1))
    Km = sp.csr_matrix(D @ K @ D) / (force_unit * length_unit)
    Mm = sp.csr_matrix(D @ M @ D) / (mass_unit * length_unit**2)
    if kaa:
        free = np.array([(int(ids[i // 6]), i % 6 + 1) not in held for i in range(K.shape[0])])
        idx = np.nonzero(free)[0]
        names = {"KAA": Km[idx][:, idx], "MAA": Mm[idx][:, idx]}
    else:
        names = {"KGG": Km, "MGG": Mm}
    op4.write(str(folder / "beam.op4"), names)
    return {"ids": [int(g) for g in ids], "op4": folder / "beam.op4", "bdf": bdf}
