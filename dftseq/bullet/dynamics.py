"""Motor dynamics of the elementary behaviours as pure functions (no pybullet).

Heading and speed follow the attractor dynamics of Schoener & Dose / Bicho: the goal bearing is
an attractor of the heading, d phi/dt = -lambda sin(phi - psi_goal), and each IR reading adds a
repulsive forcelet lambda_i (phi - psi_i) exp(-(phi - psi_i)^2 / 2 sigma^2) whose strength decays
with distance. The arm reaches through damped-least-squares resolved rates on the planar RRR
Jacobian of joints 2-4 (youBot zero = upright, joint axes -y as in Webots).
"""

from __future__ import annotations

import numpy as np

# planar RRR arm: upper arm, forearm, wrist-to-TCP (0.081 + 0.115)
L_ARM = np.array([0.155, 0.135, 0.196])
SHOULDER_OFFSET = 0.033  # shoulder (joint 2) ahead of the platform axis (joint 1)
PLATFORM_LIMIT = 2.9496  # rad: arm joint 1's range is +-169 deg (the youBot URDF's limit)


def wrap(a: float | np.ndarray) -> float | np.ndarray:
    """Angle(s) wrapped to (-pi, pi]."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def heading_attractor(bearing: float, gain: float) -> float:
    """Turn rate towards a goal at ``bearing`` (rad, body frame): lambda sin(psi - phi)."""
    return float(gain * np.sin(bearing))


def ir_forcelets(ranges: np.ndarray, angles: np.ndarray, max_range: float, strength: float,
                 decay: float, sigma: float, weights: np.ndarray | None = None) -> float:
    """Sum of repulsive forcelets of obstacles seen at ``angles`` (body frame) and ``ranges``,
    each scaled by ``weights`` (see :func:`goal_fade`)."""
    seen = ranges < max_range
    if not np.any(seen):
        return 0.0
    psi = angles[seen]
    lam = strength * np.exp(-ranges[seen] / decay)
    if weights is not None:
        lam = lam * weights[seen]
    return float(np.sum(lam * (0.0 - psi) * np.exp(-(psi**2) / (2 * sigma**2))))


def goal_fade(ranges: np.ndarray, angles: np.ndarray, origins: np.ndarray, goal: np.ndarray,
              radius: float, margin: float = 0.03, width: float = 0.01) -> np.ndarray:
    """Forcelet weights (0..1) that fade a ray's repulsion where it sees the goal itself.

    A ray that points at the goal (within the goal's angular extent ``radius`` seen from the
    ray's origin) and hits something no nearer than the goal's near side minus ``margin``
    sees the goal, an obstacle that the robot must reach: its forcelet fades smoothly
    (Bicho et al. 2000 weight obstacles by distance; here the goal distance bounds them).
    ``origins`` (n, 2) and ``goal`` (2,) are in the body frame.
    """
    d = goal[None, :] - origins
    dist = np.hypot(d[:, 0], d[:, 1])
    off = np.abs(wrap(np.arctan2(d[:, 1], d[:, 0]) - angles))
    extent = np.arctan2(radius, np.maximum(dist, 1e-6)) + 0.15
    towards = np.exp(-0.5 * (off / extent) ** 2)
    beyond = 1.0 / (1.0 + np.exp(np.clip(-(ranges - (dist - radius - margin)) / width, -50, 50)))
    return 1.0 - towards * beyond


def approach_command(pose: np.ndarray, point: np.ndarray, goal: np.ndarray, v_max: float,
                     heading_gain: float, speed_distance: float,
                     dead_zone: float = 0.0) -> tuple[float, float, float]:
    """Body-frame (vx, vy, omega) that brings body-fixed ``point`` onto world ``goal`` (x, y).

    The base turns so the direction of ``point`` faces the goal (heading attractor) and moves
    along that direction with speed v_max tanh(distance error / speed_distance), scaled down
    while the heading error is large. Within ``dead_zone`` of the goal distance the speed is 0
    (the error is shrunk by it), so the base comes to rest inside a CoS tolerance.
    """
    c = pose[:2]
    d = goal - c
    alpha = float(np.arctan2(point[1], point[0]))
    delta = float(wrap(np.arctan2(d[1], d[0]) - pose[2] - alpha))
    omega = heading_attractor(delta, heading_gain)
    err = float(np.hypot(*d) - np.hypot(*point))
    err = float(np.sign(err) * max(abs(err) - dead_zone, 0.0))
    v = v_max * np.tanh(err / speed_distance) * max(np.cos(delta), 0.0) ** 2
    return float(v * np.cos(alpha)), float(v * np.sin(alpha)), omega


def body_point_world(pose: np.ndarray, point: np.ndarray) -> np.ndarray:
    """A body-frame (x, y) point in world coordinates."""
    cy, sy = np.cos(pose[2]), np.sin(pose[2])
    return pose[:2] + np.array([cy * point[0] - sy * point[1], sy * point[0] + cy * point[1]])


def world_to_body(pose: np.ndarray, p: np.ndarray) -> np.ndarray:
    """A world (x, y) point in body coordinates."""
    d = p[:2] - pose[:2]
    cy, sy = np.cos(pose[2]), np.sin(pose[2])
    return np.array([cy * d[0] + sy * d[1], -sy * d[0] + cy * d[1]])


def planar_fk(q: np.ndarray) -> tuple[float, float, float]:
    """TCP radial distance and height relative to the shoulder, and pitch (pi = down)."""
    theta = -np.cumsum(q)
    r = float(np.sum(L_ARM * np.sin(theta)))
    z = float(np.sum(L_ARM * np.cos(theta)))
    return r, z, float(theta[-1])


def planar_jacobian(q: np.ndarray) -> np.ndarray:
    """d(r, z, pitch)/d(q2, q3, q4) of :func:`planar_fk`."""
    theta = -np.cumsum(q)
    cr = L_ARM * np.cos(theta)
    sz = L_ARM * np.sin(theta)
    J = np.empty((3, 3))
    for j in range(3):
        J[0, j] = -np.sum(cr[j:])
        J[1, j] = np.sum(sz[j:])
        J[2, j] = -1.0
    return J


def dls_rates(q: np.ndarray, error: np.ndarray, gain: float, damping: float,
              pitch_weight: float = 0.3) -> np.ndarray:
    """Damped-least-squares joint rates for a (r, z, pitch) error: J^T (J J^T + l^2 I)^-1 k e."""
    J = planar_jacobian(q)
    W = np.diag([1.0, 1.0, pitch_weight])
    Jw = W @ J
    e = W @ error
    return Jw.T @ np.linalg.solve(Jw @ Jw.T + damping**2 * np.eye(3), gain * e)


def platform_rate(angle_error: float, gain: float, limit: float) -> float:
    """Arm-platform attractor: d q1/dt = lambda sin(error), capped at the joint speed limit."""
    return float(np.clip(gain * np.sin(angle_error), -limit, limit))
