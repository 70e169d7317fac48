"""Road vehicles on axles: rigid trucks (the half and full car among them) and the
tractor-semitrailer, planar or with a left and a right wheel per axle.

Conventions: see :mod:`.library` and :mod:`.assembly`. Planar (no ``track_width``):
one wheel per axle, the per-axle keys are per axle. With ``track_width``: every axle
has a left wheel (y = +track/2) and a right wheel (y = -track/2), the bodies roll,
and the wheel, suspension and tyre values are per wheel (a number for all, a list per
axle or a list per wheel); wheels, suspensions and contacts are numbered axle by axle,
left before right: contact 2i - 1 is the left and 2i the right wheel of axle i.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..model import VehicleModel
from .assembly import PlanarAssembly

_WHEEL_KEYS = ("wheel_mass", "suspension_stiffness", "tyre_stiffness", "suspension_damping", "tyre_damping")


def per_wheel(value, n_axles: int, sides: int) -> np.ndarray:
    """A number, a list per axle or (sides = 2) a list per wheel -> one value per wheel."""
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.size == 1:
        return np.full(n_axles * sides, float(arr[0]))
    if arr.size == n_axles:
        return np.repeat(arr, sides)
    if arr.size == n_axles * sides:
        return arr
    raise ValueError(f"expected 1, {n_axles} (per axle) or {n_axles * sides} (per wheel) values, got {arr.size}")


def wheel_layout(offsets: np.ndarray, track_width) -> list[tuple[int, float, float]]:
    """(axle index, offset, lateral position) of every wheel, axle by axle, left first."""
    if track_width is None:
        return [(i, float(d), 0.0) for i, d in enumerate(offsets)]
    tw = per_wheel(track_width, len(offsets), 1)
    return [(i, float(d), side * tw[i] / 2.0) for i, d in enumerate(offsets) for side in (1.0, -1.0)]


def _wheel_values(kw: dict, n_axles: int, sides: int) -> dict:
    return {k: per_wheel(kw[k], n_axles, sides) for k in _WHEEL_KEYS}


def _add_wheels(a: PlanarAssembly, carriers: Sequence[str], layout, v: dict) -> None:
    for j in range(len(layout)):
        a.add_body(f"wheel[{j + 1}]", v["wheel_mass"][j], carrier=carriers[j])
    for j, (_, d, y) in enumerate(layout):
        w = f"wheel[{j + 1}]"
        a.add_spring(a.point(carriers[j], d, y), a.point(w), v["suspension_stiffness"][j],
                     v["suspension_damping"][j], f"suspension[{j + 1}]")
        a.add_contact(a.point(w), "linear", v["tyre_stiffness"][j], v["tyre_damping"][j], d, carrier=w, lateral=y)


def _check_roll(track_width, roll_inertias) -> None:
    given = [r is not None for r in roll_inertias]
    if track_width is None and any(given):
        raise ValueError("a roll inertia needs track_width (left and right wheels)")
    if track_width is not None and not all(given):
        raise ValueError("left and right wheels (track_width) need the roll inertia of every body")


def rigid_truck(body_mass: float, pitch_inertia: float, axle_offsets: Sequence[float], cg_offset: float,
                wheel_mass, suspension_stiffness, tyre_stiffness, suspension_damping=0.0, tyre_damping=0.0,
                gravity: float = 9.81, kind: str = "truck", cg_height: float = 0.0, track_width=None,
                roll_inertia: float | None = None) -> VehicleModel:
    """One rigid body (bounce, pitch; roll with left and right wheels) on N axles; the half
    car is the case N = 2, the full car the case N = 2 with ``track_width``.

    ::

                      cg (offset d_g, cg_height above the road)
          +-----------x--------------------+   body.z, body.pitch (nose down +)
          +--------------------------------+   [body.roll, left side up +]
            |  |           |  |      |  |      suspension[i]: k_s,i c_s,i
           [w1]           [w2]      [w3]       wheel[i].z, wheel_mass_i
            |  |           |  |      |  |      tyre i: k_t,i c_t,i (unilateral)
        ====o==============o=========o====
           d=0            d_2       d_3        offsets behind the front axle

        seen from behind, with track_width t:   [ w_left ]----body----[ w_right ]
                                                   y = +t/2             y = -t/2
    """
    _check_roll(track_width, [roll_inertia])
    offsets = np.asarray(axle_offsets, dtype=float)
    layout = wheel_layout(offsets, track_width)
    v = _wheel_values(dict(wheel_mass=wheel_mass, suspension_stiffness=suspension_stiffness,
                           tyre_stiffness=tyre_stiffness, suspension_damping=suspension_damping,
                           tyre_damping=tyre_damping), len(offsets), 1 if track_width is None else 2)
    a = PlanarAssembly(gravity)
    a.add_body("body", body_mass, pitch_inertia, cg_offset, roll_inertia, height=cg_height)
    _add_wheels(a, ["body"] * len(layout), layout, v)
    return a.finish(kind)


def tractor_semitrailer(tractor_mass: float, tractor_pitch_inertia: float, tractor_axle_offsets: Sequence[float],
                        tractor_cg_offset: float, kingpin_offset: float, trailer_mass: float,
                        trailer_pitch_inertia: float, trailer_cg_offset: float, trailer_axle_offsets: Sequence[float],
                        wheel_mass, suspension_stiffness, tyre_stiffness, suspension_damping=0.0, tyre_damping=0.0,
                        gravity: float = 9.81, tractor_cg_height: float = 0.0, trailer_cg_height: float = 0.0,
                        kingpin_height: float = 0.0, track_width=None, tractor_roll_inertia: float | None = None,
                        trailer_roll_inertia: float | None = None) -> VehicleModel:
    """Tractor and semitrailer joined at the fifth wheel (a pin: same vertical motion).

    ::

                              kingpin (offset d_k on the tractor, 0 on the trailer)
          +---------+        v
          | tractor |=======o===============================+   trailer.pitch
          +--x------+       +----------x--------------------+   (trailer.z follows)
            |  |    |  |                  |  |    |  |    |  |
           [w1]    [w2]                  [w3]    [w4]    [w5]
        ====o=======o=====================o=======o=======o====
        tractor axle offsets from the front axle; trailer offsets and trailer cg from
        the kingpin; contact offsets are all from the front axle.

    Generalized coordinates: ``tractor.z``, ``tractor.pitch`` [``tractor.roll``],
    ``trailer.pitch`` [``trailer.roll``] and the wheels; the trailer's bounce follows
    from the pin, ``trailer.z = tractor.z + (d_k - d_g1) tractor.pitch + d_g2 trailer.pitch``.
    With left and right wheels the kingpin is a ball joint on the centre line: the
    trailer rolls on its own axles. The trailer passes its longitudinal force to the
    tractor at ``kingpin_height``.
    """
    _check_roll(track_width, [tractor_roll_inertia, trailer_roll_inertia])
    t_off = np.asarray(tractor_axle_offsets, dtype=float)
    s_off = np.asarray(trailer_axle_offsets, dtype=float)
    n_axles = len(t_off) + len(s_off)
    layout = wheel_layout(np.concatenate([t_off, s_off + kingpin_offset]), track_width)
    v = _wheel_values(dict(wheel_mass=wheel_mass, suspension_stiffness=suspension_stiffness,
                           tyre_stiffness=tyre_stiffness, suspension_damping=suspension_damping,
                           tyre_damping=tyre_damping), n_axles, 1 if track_width is None else 2)
    a = PlanarAssembly(gravity)
    a.add_body("tractor", tractor_mass, tractor_pitch_inertia, tractor_cg_offset, tractor_roll_inertia,
               height=tractor_cg_height)
    a.add_body("trailer", trailer_mass, trailer_pitch_inertia, trailer_cg_offset + kingpin_offset,
               trailer_roll_inertia, height=trailer_cg_height, carrier="tractor", link_height=kingpin_height)
    _add_wheels(a, ["tractor" if axle < len(t_off) else "trailer" for axle, _, _ in layout], layout, v)
    # physical: [z1, th1, (r1), z2, th2, (r2), w...]; generalized: all but trailer.z
    names = list(a.names)
    iz2 = names.index("trailer.z")
    keep = [i for i in range(len(names)) if i != iz2]
    T = np.zeros((len(names), len(keep)))
    for j, i in enumerate(keep):
        T[i, j] = 1.0
    gen = {names[i]: j for j, i in enumerate(keep)}
    T[iz2, gen["tractor.z"]] = 1.0
    T[iz2, gen["tractor.pitch"]] = kingpin_offset - tractor_cg_offset
    T[iz2, gen["trailer.pitch"]] = trailer_cg_offset
    return a.finish("tractor_semitrailer", T, [names[i] for i in keep], [a.units[i] for i in keep])
