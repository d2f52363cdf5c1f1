"""A run seen from the leader: positions in the main target's own frame.

Eq. (1) places every secondary target at a fixed point ``D_i (cos Phi_i, sin Phi_i)`` of the
frame attached to the main target (origin at its centre, x along its heading). Expressed in
that frame, a run shows the robots converging onto fixed nodes, and range points gathered
over many samples land on the leader's body, whatever its motion in the world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics import wrap_angle
from ..sensing import cast_rays


def to_leader_frame(points, leader) -> np.ndarray:
    """World points ``(T, ..., 2)`` in the frame of the leader's poses ``(T, 3)`` [m]."""
    p = np.asarray(points, dtype=float)
    lead = np.asarray(leader, dtype=float)
    lead = lead.reshape((len(lead),) + (1,) * (p.ndim - 2) + (3,))
    rel = p - lead[..., :2]
    c, s = np.cos(lead[..., 2]), np.sin(lead[..., 2])
    return np.stack([c * rel[..., 0] + s * rel[..., 1], -s * rel[..., 0] + c * rel[..., 1]], axis=-1)


@dataclass(frozen=True)
class LeaderFrameView:
    """A run's poses in the leader's frame at each sample; plotting reads it like a SimResult.

    Attributes
    ----------
    scenario : Scenario
    t : (T+1,) sample times [s]
    leader : (T+1, 3) the leader's pose in its own frame: zeros
    pose : (T+1, N, 3) the robots' poses relative to the leader [m, m, rad]
    target : (T+1, N, 2) the secondary targets relative to the leader [m]
    ellipse : (T+1, N, 5) ``(h, k, a, b, angle)`` of the ellipses the robots use, relative
        to the leader
    """

    scenario: object
    t: np.ndarray
    leader: np.ndarray
    pose: np.ndarray
    target: np.ndarray
    ellipse: np.ndarray


def leader_frame_view(result) -> LeaderFrameView:
    """Express a :class:`~formation_lib.simulation.SimResult` in the leader's frame."""
    lead = result.leader
    pose = np.empty_like(result.pose)
    pose[..., :2] = to_leader_frame(result.pose[..., :2], lead)
    pose[..., 2] = wrap_angle(result.pose[..., 2] - lead[:, None, 2])
    ellipse = result.ellipse.copy()
    ellipse[..., :2] = to_leader_frame(result.ellipse[..., :2], lead)
    ellipse[..., 4] = wrap_angle(result.ellipse[..., 4] - lead[:, None, 2])
    return LeaderFrameView(
        scenario=result.scenario,
        t=result.t,
        leader=np.zeros_like(lead),
        pose=pose,
        target=to_leader_frame(result.target, lead),
        ellipse=ellipse,
    )


def range_points(result, samples, robots=None) -> np.ndarray:
    """The range points the robots' beams return at ``samples``, in the leader's frame.

    The beams are cast from the run's recorded poses without noise (the paper's sensors, Fig.
    5). In the leader's frame the points of different samples share one body, so together
    they are the sequential data of section IV without the carrying of
    :mod:`formation_lib.detection`.

    Parameters
    ----------
    result : SimResult
    samples : array_like of int
        Sample indices.
    robots : sequence of int, optional
        Whose beams; default all (the pooled data of the cooperative mode).

    Returns
    -------
    ndarray, shape (n, 2)
        The hits [m], misses dropped.
    """
    sc = result.scenario
    ks = np.asarray(samples, dtype=int)
    if ks.ndim != 1 or len(ks) == 0 or ks.min() < 0 or ks.max() >= len(result.t):
        raise ValueError(f"samples must be sample indices in [0, {len(result.t) - 1}]")
    who = list(range(sc.n_robots)) if robots is None else list(robots)
    if not who or any(not 0 <= i < sc.n_robots for i in who):
        raise ValueError(f"robots must be indices in [0, {sc.n_robots - 1}], got {robots!r}")
    out = []
    for k in ks:
        hits, _ = cast_rays(
            result.pose[k, who],
            sc.robot.radius,
            sc.sensors.directions,
            sc.sensors.max_range,
            result.leader[k],
            sc.leader.side,
        )
        out.append(to_leader_frame(hits.reshape(1, -1, 2), result.leader[k : k + 1])[0])
    pts = np.vstack(out)
    return pts[np.isfinite(pts).all(axis=1)]
