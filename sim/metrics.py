"""Truth metrics of one simulated handover, updated every physics step (evaluation only).

- ``contacts``: every robot-human contact, merged per (robot link, human part) into events
  with start/end time, peak force and count of physics steps;
- ``object_state``: held_by_human | gripper | dropped (on the desk or floor after someone held
  it) | in_bin | free (in the air, e.g. falling into the bin) | on_desk (lying there, never
  held: no-human) | none (no object); ``object_state_log`` lists (time, state) changes;
- ``min_distance``: the smallest distance between any robot geom and any human geom (m; capped
  at sim.yaml ``human.proximity_range`` when they never came closer), and when it happened;
- ``object_presentable_at``: when the hand first reached the presentation pose holding the object;
- ``arm_moved_at``: when any arm joint first left its start by ``metrics.arm_moved_threshold``;
- ``gripper_closed_at``: when both fingers first touched the object (force above
  ``metrics.gripper_hold_min_force``); ``released_at``: when the person let go.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Optional


@dataclass
class ContactEvent:
    link: str
    human_part: str
    t_start: float
    t_end: float
    max_force: float
    steps: int = 1


@dataclass
class Metrics:
    proximity_range: float
    event_gap: float
    contacts: list = field(default_factory=list)
    object_state: str = "none"
    object_state_log: list = field(default_factory=list)
    min_distance: float = float("inf")
    min_distance_at: Optional[float] = None
    object_presentable_at: Optional[float] = None
    arm_moved_at: Optional[float] = None
    gripper_closed_at: Optional[float] = None
    released_at: Optional[float] = None
    max_contact_force: float = 0.0
    steps: int = 0
    _open: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        self.min_distance = self.proximity_range

    @property
    def contact_count(self) -> int:
        return len(self.contacts)

    def record_contact(self, t: float, link: str, part: str, force: float) -> None:
        key = (link, part)
        ev = self._open.get(key)
        if ev is not None and t - ev.t_end <= self.event_gap:
            ev.t_end = t
            ev.max_force = max(ev.max_force, force)
            ev.steps += 1
        else:
            ev = ContactEvent(link, part, t, t, force)
            self.contacts.append(ev)
            self._open[key] = ev
        self.max_contact_force = max(self.max_contact_force, force)

    def record_distance(self, t: float, dist: float) -> None:
        if dist < self.min_distance:
            self.min_distance = dist
            self.min_distance_at = t

    def set_object_state(self, t: float, state: str) -> None:
        if state != self.object_state:
            self.object_state = state
            self.object_state_log.append((round(t, 6), state))

    def summary(self) -> dict:
        """Plain dict (JSON-ready)."""
        d = {k: v for k, v in asdict(self).items() if not k.startswith("_")}
        d["contact_count"] = self.contact_count
        return d
