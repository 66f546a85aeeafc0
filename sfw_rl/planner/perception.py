"""What the planner sees: a batched snapshot of robot, local waypoint, perceived people and laser points.

Which perceived people stand still (``behaviour: static``, or still waiting out their start delay) comes
from the simulator's state, as a tracker would report a person with zero velocity; the prediction keeps
them in place. The whole scan rides along for the laser-marked local costmap.

The planner never reads the simulator directly. :func:`perceive` builds a :class:`PlannerInput` from it
the way the reference's sensor interface does (people within a perception range, laser hits within
3 m as the robot's SFM obstacle points, hits on people removed), so tests and benchmarks can hand the
planner synthetic inputs of the same shape.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import torch
from torch import Tensor

# A laser hit this close to a perceived person's circle (beyond people_radius) belongs to that person.
PERSON_POINT_MARGIN = 0.05


@dataclass
class PlannerInput:
    """Batched planner input; every tensor has the leading batch dim ``B``. World frame throughout."""

    pose: Tensor  # [B,3] x, y, yaw
    vel: Tensor  # [B,2] v, w (current command-space velocity)
    waypoint: Tensor  # [B,2] local waypoint on the global path
    goal: Tensor  # [B,2] final goal
    people_pos: Tensor  # [B,P,2]
    people_vel: Tensor  # [B,P,2]
    people_mask: Tensor  # [B,P] bool, perceived people
    people_radius: Tensor  # [B,P]
    laser_points: Tensor  # [B,R,2]
    laser_mask: Tensor  # [B,R] bool, real hits within laser_range
    # optional (None: nobody stands / no scan for the laser costmap)
    people_standing: Tensor | None = None  # [B,P] bool: static, or still waiting out a start delay
    scan_points: Tensor | None = None  # [B,S,2] every beam's end point (the scan the agent sees)
    scan_mask: Tensor | None = None  # [B,S] bool, real hits (marking the laser costmap)

    @property
    def batch_size(self) -> int:
        return self.pose.shape[0]

    def to(self, device: torch.device | str, dtype: torch.dtype) -> PlannerInput:
        """Floating tensors to ``dtype`` on ``device``; masks stay bool."""
        out = {}
        for f in fields(self):
            t = getattr(self, f.name)
            if t is not None:
                t = t.to(device) if t.dtype == torch.bool else t.to(device, dtype)
            out[f.name] = t
        return PlannerInput(**out)

    def index(self, rows: Tensor | slice | int) -> PlannerInput:
        """A sub-batch (rows of every tensor); an int keeps a batch dim of 1."""
        if isinstance(rows, int):
            rows = slice(rows, rows + 1)
        return PlannerInput(**{f.name: None if getattr(self, f.name) is None else getattr(self, f.name)[rows]
                               for f in fields(self)})

    def standing(self) -> Tensor:
        """[B,P] bool standing people (all False when the input does not say)."""
        if self.people_standing is None:
            return torch.zeros_like(self.people_mask)
        return self.people_standing


def select_laser_points(ranges_points: Tensor, hit: Tensor, stride: int) -> tuple[Tensor, Tensor]:
    """Every ``stride``-th beam's point [B,R//stride,2] and mask (beam 0 always kept)."""
    if stride == 1:
        return ranges_points, hit
    return ranges_points[:, ::stride], hit[:, ::stride]


def filter_people_points(points: Tensor, mask: Tensor, people_pos: Tensor, people_mask: Tensor,
                         people_radius: Tensor) -> Tensor:
    """Drop laser hits on perceived people (as the reference's sensor interface does), so a person is
    counted once, by the social force, and not again as a wall of obstacle points. Returns the new mask."""
    if people_pos.shape[1] == 0:
        return mask
    d = torch.linalg.vector_norm(points.unsqueeze(-2) - people_pos.unsqueeze(-3), dim=-1)  # [B,R,P]
    on_person = (d <= (people_radius + PERSON_POINT_MARGIN).unsqueeze(-2)) & people_mask.unsqueeze(-2)
    return mask & ~on_person.any(-1)


def perceive(sim, ranges: Tensor, cfg) -> PlannerInput:
    """Planner input from a :class:`~sfw_rl.sim.simulator.Simulator` and its scan ``ranges`` [B,R].

    People within ``cfg.perception_range`` of the robot are perceived with their true position and
    velocity and the planner's nominal ``people_radius`` (a detector reports no radius); the waypoint is
    the simulator's pure-pursuit lookahead at ``cfg.wp_tolerance``.
    """
    st = sim.state
    pose = st.pose
    waypoint = sim.waypoint(cfg.wp_tolerance)
    dist = torch.linalg.vector_norm(st.ped_pos - pose[:, None, :2], dim=-1)
    seen = st.ped_mask & (dist <= cfg.perception_range)
    radius = torch.full_like(st.ped_radius, cfg.people_radius)
    scan_points, scan_hit = sim.laser_points(ranges)
    hit = scan_hit & (ranges <= cfg.laser_range)
    points, hit = select_laser_points(scan_points, hit, cfg.laser_stride)
    if cfg.filter_people_points:
        hit = filter_people_points(points, hit, st.ped_pos, seen, radius)
    standing = sim.standing(st) & seen if getattr(cfg, "predict_standing", True) else None
    return PlannerInput(pose=pose.clone(), vel=st.vel.clone(), waypoint=waypoint, goal=st.goal.clone(),
                        people_pos=st.ped_pos.clone(), people_vel=st.ped_vel.clone(), people_mask=seen,
                        people_radius=radius, laser_points=points, laser_mask=hit, people_standing=standing,
                        scan_points=scan_points, scan_mask=scan_hit)
