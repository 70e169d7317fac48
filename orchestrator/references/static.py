"""The static deflection a sweep's DAF is taken against.

The vehicle's static wheel loads (its static equilibrium on a rigid flat track, the
weight of wheelsets riding on the track included) crawl across the bridge; at each
monitor the largest sag of the quasi-static response with the bridge's own kept
modes (mass-normalised, so the modal stiffness is omega^2)::

    u_static(x_m; xi) = sum_j phi_j(x_m) sum_a phi_j(xi - d_a) Fz_a / omega_j^2

for leading-contact positions xi from the entry until the last contact has left
(``d_a``: contact offsets, ``Fz_a < 0``). ``DAF = |uz_min| / |u_static_min|``, the
dynamic amplification of the same model; it is the Eurocode ``1 + phi'`` when the
kept modes resolve the static deflection (check with the modes of ``vbi modes``:
for a simply supported span the first mode alone gives 98.6 % of the midspan value).
"""

from __future__ import annotations

import numpy as np

#: Spacing of the crawl positions, m (the influence line is smooth at its peak).
CRAWL_STEP = 0.02


def static_wheel_loads(vehicle) -> np.ndarray:
    """Fz of each contact at rest on a rigid flat track, N (weight: negative)."""
    from vehicle_fmu.vehicle_kernels.model import contact_forces, static_equilibrium, track_loads

    model = vehicle.model
    n = model.n_contacts
    if model.n_dofs:
        x = static_equilibrium(model)
        F = contact_forces(model, -model.contact_map @ x, np.zeros(n))
    else:
        F = contact_forces(model, np.zeros(n), np.zeros(n))
    return -np.asarray(track_loads(model, F), dtype=float)


def static_deflections(scenario) -> dict[str, float]:
    """Monitor name -> the largest static sag (min uz, m, <= 0) as the vehicle crawls across."""
    from bridge_fmu.build import modal_model
    from bridge_fmu.kernels.modal.shapes import shape_values

    bridge, vehicle = scenario.bridge, scenario.vehicle
    model = modal_model(bridge)
    Fz = static_wheel_loads(vehicle)
    offsets = np.asarray(vehicle.contact_offsets, dtype=float)
    paths = np.asarray(vehicle.contact_paths, dtype=int) - 1
    length = max(p.length for p in model.paths)
    xi = np.arange(0.0, length + offsets.max() + CRAWL_STEP, CRAWL_STEP)
    # generalized static load per position, shape (n_positions, n_modes)
    p = np.zeros((xi.size, model.n_modes))
    for a in range(offsets.size):
        p += shape_values(model.paths[paths[a]], xi - offsets[a]) * Fz[a]
    q = p / model.omega ** 2
    out = {}
    for m in bridge.monitors:
        phi = shape_values(model.paths[m.path - 1], np.array([m.s]))[0]
        out[m.name] = float(min(0.0, np.min(q @ phi)))
    return out
