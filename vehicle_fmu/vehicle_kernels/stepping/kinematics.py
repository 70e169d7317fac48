"""Longitudinal kinematics: constant speed or constant acceleration (braking to rest)."""

from __future__ import annotations

import math

import numpy as np


def travelled(t: float, speed: float, acceleration: float) -> tuple[float, float, float]:
    """Distance, speed and acceleration of the vehicle at time ``t``.

    Parameters
    ----------
    t : float
        Time since the start of the run, s (>= 0).
    speed : float
        Initial speed v0, m/s (>= 0).
    acceleration : float
        Constant acceleration a, m/s^2; a braking vehicle (a < 0) stops at
        ``t = -v0 / a`` and stays there.

    Returns
    -------
    distance : float
        m.
    velocity : float
        m/s.
    accel : float
        m/s^2 (0 once stopped).
    """
    if acceleration < 0.0:
        t_stop = -speed / acceleration
        if t >= t_stop:
            return speed * t_stop + 0.5 * acceleration * t_stop ** 2, 0.0, 0.0
    return speed * t + 0.5 * acceleration * t * t, speed + acceleration * t, acceleration


def time_to_travel(distance: float, speed: float, acceleration: float) -> float | None:
    """Time in s at which the motion of :func:`travelled` has covered ``distance`` m (> 0),
    or None if it never does (standing, or braking to rest before)."""
    if abs(acceleration) < 1e-15:
        return distance / speed if speed > 0 else None
    disc = speed * speed + 2 * acceleration * distance
    if disc < 0:
        return None  # brakes to rest before
    return (-speed + math.sqrt(disc)) / acceleration


def travelled_many(t: np.ndarray, speed: float, acceleration: float) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`travelled`: distance (m) and speed (m/s) at times t (s)."""
    t = np.asarray(t, dtype=float)
    if acceleration < 0.0:
        t = np.minimum(t, -speed / acceleration)
    return speed * t + 0.5 * acceleration * t * t, speed + acceleration * t


def acceleration_many(t: np.ndarray, speed: float, acceleration: float) -> np.ndarray:
    """Vectorised acceleration of :func:`travelled` at times t (s): ``acceleration``, 0 once stopped."""
    t = np.asarray(t, dtype=float)
    if acceleration < 0.0:
        return np.where(t >= -speed / acceleration, 0.0, acceleration)
    return np.full(t.shape, float(acceleration))


def contact_positions(t: float, start: float, speed: float, acceleration: float,
                      offsets: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Path coordinate of every contact, m, shape (n_contacts,), and the common v, a.

    ``start`` is the path coordinate of the leading contact at t = 0; contact k is
    ``offsets[k]`` behind it.
    """
    dist, v, a = travelled(t, speed, acceleration)
    return start + dist - offsets, v, a
