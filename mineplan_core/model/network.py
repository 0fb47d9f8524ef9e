"""Physical network -> the expanded place network the time-space network is built on.

Paper Section 3.3, the space half: load-outs split into entry and exit (with a
way through for a train that only passes), links of capacity d > 1 split by dummy
nodes, sidings given a siding node where trains may wait. Every movement between
places is a *space arc* with a duration in whole time steps; the time-space
network (`timespace.py`) copies each one per time. Nothing here knows about trains or time instants.

Train classes (issue 21) share this one topology: every space arc has a duration
per class (`class_steps`, index 0 = no class, then `Scenario.train_classes` in
order), derived the way the base duration is (see docs/model.md, *Train classes*).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .scenario import Scenario

RUN, WAIT, LOAD = 0, 1, 2  # space-arc kinds


@dataclass(frozen=True)
class Place:
    """A node of the expanded network (one per station/junction, two per load-out, ...)."""

    id: str
    kind: str  # station | junction | loadout_in | loadout_out | siding | dummy
    node: str | None  # the physical node it belongs to, if any
    link: str | None  # the physical link it lies on, if any (siding and dummy places)
    group: int  # node-capacity group (paper: node capacity constraint)
    can_wait: bool
    km: float
    direction: int = 0  # a siding place: +1 facing from -> to, -1 facing back


@dataclass(frozen=True)
class Resource:
    """Something a limited number of trains may occupy at once (paper: Iden(i, j))."""

    id: str
    kind: str  # segment | siding | loader
    link: str | None
    capacity: int


@dataclass(frozen=True)
class Group:
    """Places sharing one node capacity: a station's tracks, a load-out's loop."""

    id: str
    capacity: int


@dataclass
class PlaceNetwork:
    """The expanded network as arrays; space arc `a` runs arc_from[a] -> arc_to[a]."""

    step_min: float
    places: list[Place]
    groups: list[Group]
    resources: list[Resource]
    arc_from: np.ndarray
    arc_to: np.ndarray
    arc_steps: np.ndarray
    arc_kind: np.ndarray
    arc_link: np.ndarray  # physical link index, -1 for waiting at stations / loading
    arc_dir: np.ndarray  # +1 along the link's from->to, -1 against, 0 none
    arc_resources: list[tuple[int, ...]]
    #: physical links whose opposing directions need an explicit exclusion (capacity > 1)
    direction_links: list[int]
    link_ids: list[str]
    node_ids: list[str] = field(default_factory=list)
    #: physical node a RUN arc's link traversal leaves / enters (-1 for other arcs)
    arc_enter_node: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    arc_leave_node: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    place_index: dict[str, int] = field(default_factory=dict)
    #: per train class (0 = no class, then `Scenario.train_classes` in order): each
    #: space arc's duration in steps for that class; [arc_steps] without classes
    class_steps: list[np.ndarray] = field(default_factory=list)
    #: the class id of each entry of `class_steps` (None: no class)
    class_ids: list[str | None] = field(default_factory=lambda: [None])

    def __post_init__(self) -> None:
        self.place_index = {p.id: i for i, p in enumerate(self.places)}
        if not self.class_steps:
            self.class_steps = [self.arc_steps]

    def steps_for(self, cls: int) -> np.ndarray:
        """Each space arc's duration in steps for train class index `cls` (0: no class)."""
        return self.class_steps[cls]

    def class_index(self, class_id: str | None) -> int:
        """The index into `class_steps` of class `class_id` (None: 0, no class)."""
        return self.class_ids.index(class_id)

    @property
    def n_places(self) -> int:
        return len(self.places)

    @property
    def n_arcs(self) -> int:
        return len(self.arc_from)

    def arrival_place(self, node_id: str) -> int:
        """Where a train that arrives at a physical node stands (a load-out's entry)."""
        return self.place_index.get(f"{node_id}:in", self.place_index.get(node_id, -1))

    def departure_place(self, node_id: str) -> int:
        """Where a train that leaves a physical node stands (a load-out's exit)."""
        return self.place_index.get(f"{node_id}:out", self.place_index.get(node_id, -1))


def steps(minutes: float, step_min: float, cap: int | None = None) -> int:
    """Minutes rounded up to whole time steps (a run never gets shorter).

    With `cap`, never more than `cap`: an arc longer than the horizon cannot be
    used anyway, and a run of 1e300 minutes must not become a 1e300-step integer.
    """
    n = minutes / step_min
    if cap is not None and n >= cap:
        return cap
    return max(1, math.ceil(n - 1e-9))


def split_steps(total: int, parts: int) -> list[int]:
    """Split `total` steps into `parts` near-equal whole-step pieces (paper: proportional)."""
    base, extra = divmod(total, parts)
    return [base + (1 if i < extra else 0) for i in range(parts)]


class _Builder:
    def __init__(self, step_min: float, n_classes: int = 1):
        self.step = step_min
        self.n_classes = n_classes
        self.places: list[Place] = []
        self.index: dict[str, int] = {}
        self.groups: list[Group] = []
        self.resources: list[Resource] = []
        #: (from, to, steps per class, kind, link, direction, resources)
        self.arcs: list[tuple[int, int, tuple[int, ...], int, int, int, tuple[int, ...]]] = []

    def group(self, gid: str, capacity: int) -> int:
        self.groups.append(Group(gid, capacity))
        return len(self.groups) - 1

    def place(
        self, pid: str, kind: str, node, link, group: int, can_wait: bool, km: float,
        direction: int = 0,
    ):  # fmt: skip
        self.index[pid] = len(self.places)
        self.places.append(Place(pid, kind, node, link, group, can_wait, km, direction))
        return self.index[pid]

    def resource(self, rid: str, kind: str, link: str | None, capacity: int) -> int:
        self.resources.append(Resource(rid, kind, link, capacity))
        return len(self.resources) - 1

    def arc(self, u, v, n_steps, kind, link=-1, direction=0, res: tuple[int, ...] = ()):
        """`n_steps`: the arc's duration per class (a tuple), or one for every class."""
        if isinstance(n_steps, int):
            n_steps = (n_steps,) * self.n_classes
        self.arcs.append((u, v, tuple(n_steps), kind, link, direction, res))


def build_place_network(s: Scenario) -> PlaceNetwork:
    """Expand a scenario's physical network into places, space arcs and resources."""
    class_ids: list[str | None] = [None, *(c.id for c in s.train_classes)]
    b = _Builder(s.time_step_min, len(class_ids))
    longest = s.n_steps + 1  # no arc is ever longer than the whole horizon plus a step
    km = {n.id: n.km for n in s.nodes}
    for n in s.nodes:
        if n.kind == "loadout":
            g = b.group(n.id, n.loop_capacity)
            pin = b.place(f"{n.id}:in", "loadout_in", n.id, None, g, True, n.km)
            pout = b.place(f"{n.id}:out", "loadout_out", n.id, None, g, True, n.km)
            loader = b.resource(f"{n.id}:loader", "loader", None, 1)
            load = tuple(steps(s.class_loading_min(c, n.id), b.step, longest) for c in class_ids)
            b.arc(pin, pout, load, LOAD, res=(loader,))
        else:
            cap = n.tracks if n.kind == "station" else 1
            g = b.group(n.id, cap)
            b.place(n.id, n.kind, n.id, None, g, n.kind == "station", n.km)
    direction_links: list[int] = []
    for li, link in enumerate(s.links):
        a_out = b.index.get(f"{link.from_}:out", b.index.get(link.from_))
        a_in = b.index.get(f"{link.from_}:in", b.index.get(link.from_))
        z_out = b.index.get(f"{link.to}:out", b.index.get(link.to))
        z_in = b.index.get(f"{link.to}:in", b.index.get(link.to))
        fwd = tuple(steps(s.class_run_min(c, link.id, True), b.step, longest) for c in class_ids)
        back = tuple(steps(s.class_run_min(c, link.id, False), b.step, longest) for c in class_ids)
        if link.capacity > 1:
            direction_links.append(li)
        if link.kind == "siding":
            _add_siding(b, li, link, (a_out, a_in, z_out, z_in), fwd, back, km)
        else:
            _add_line(b, li, link, (a_out, a_in, z_out, z_in), fwd, back, km)
    for i, p in enumerate(b.places):
        if p.can_wait:
            res = ()
            if p.kind == "siding":
                res = tuple(
                    r
                    for r, rr in enumerate(b.resources)
                    if rr.link == p.link and rr.kind == "siding"
                )
            link_idx = [link.id for link in s.links].index(p.link) if p.link else -1
            # waiting in a siding holds it in the direction the train faces
            b.arc(i, i, 1, WAIT, link=link_idx, direction=p.direction, res=res)
    _add_passes(b)
    cols = list(zip(*b.arcs, strict=True)) if b.arcs else [()] * 7
    node_ids = [n.id for n in s.nodes]
    node_index = {nid: i for i, nid in enumerate(node_ids)}
    arc_link, arc_dir = np.asarray(cols[4], dtype=np.int64), np.asarray(cols[5], dtype=np.int64)
    leave = np.full(len(arc_link), -1, dtype=np.int64)
    enter = np.full(len(arc_link), -1, dtype=np.int64)
    arc_kind = np.asarray(cols[3], dtype=np.int64)
    per_class = np.asarray(cols[2], dtype=np.int64).reshape(len(arc_kind), len(class_ids))
    for a in np.flatnonzero((arc_dir != 0) & (arc_kind == RUN)):
        link = s.links[arc_link[a]]
        ends = (node_index[link.from_], node_index[link.to])
        leave[a], enter[a] = ends if arc_dir[a] > 0 else ends[::-1]
    return PlaceNetwork(
        step_min=s.time_step_min,
        places=b.places,
        groups=b.groups,
        resources=b.resources,
        arc_from=np.asarray(cols[0], dtype=np.int64),
        arc_to=np.asarray(cols[1], dtype=np.int64),
        arc_steps=np.ascontiguousarray(per_class[:, 0]),
        arc_kind=arc_kind,
        arc_link=arc_link,
        arc_dir=arc_dir,
        arc_resources=list(cols[6]),
        direction_links=direction_links,
        link_ids=[link.id for link in s.links],
        node_ids=node_ids,
        arc_enter_node=enter,
        arc_leave_node=leave,
        class_steps=[np.ascontiguousarray(per_class[:, k]) for k in range(len(class_ids))],
        class_ids=class_ids,
    )


def _add_line(b: _Builder, li, link, ends, fwd: tuple, back: tuple, km) -> None:
    """A main line or crossover: `capacity` segments separated by dummy nodes.

    A link shorter than `capacity` steps cannot be cut into that many whole-step
    segments; it gets as many as fit, each holding ceil(capacity / segments) trains,
    and where those add up to more than the capacity (3 trains on 2 segments of 2),
    the whole link is one more resource of exactly its capacity. `fwd` and `back` are
    the whole link's steps per train class: the segments are as many as the fastest
    class can run in whole steps, and each class's steps are split into that many.
    """
    a_out, a_in, z_out, z_in = ends
    n_seg = max(1, min(link.capacity, min(fwd), min(back)))
    seg_cap = math.ceil(link.capacity / n_seg)
    whole = ()
    if n_seg * seg_cap > link.capacity:
        whole = (b.resource(link.id, "link", link.id, link.capacity),)
    chain_out = [a_out]
    chain_in = [a_in]
    for k in range(1, n_seg):
        frac = k / n_seg
        g = b.group(f"{link.id}#{k}", seg_cap)
        pos = km[link.from_] + frac * (km[link.to] - km[link.from_])
        p = b.place(f"{link.id}#{k}", "dummy", None, link.id, g, False, pos)
        chain_out.append(p)
        chain_in.append(p)
    chain_out.append(z_out)
    chain_in.append(z_in)
    # per segment, per class: each class's whole-link steps split into n_seg parts
    fwd_parts = list(zip(*(split_steps(f, n_seg) for f in fwd), strict=True))
    back_parts = list(zip(*(split_steps(x, n_seg) for x in back), strict=True))
    for k in range(n_seg):
        r = b.resource(f"{link.id}#seg{k + 1}", "segment", link.id, seg_cap)
        b.arc(chain_out[k], chain_in[k + 1], fwd_parts[k], RUN, li, +1, (r, *whole))
        b.arc(chain_out[k + 1], chain_in[k], back_parts[k], RUN, li, -1, (r, *whole))


def _add_siding(b: _Builder, li, link, ends, fwd: tuple, back: tuple, km) -> None:
    """A passing siding: two halves around a siding node where trains may wait.

    The siding node is two places, one per direction (`L~>` from `from` towards
    `to`, `L~<` back), sharing one node-capacity group: a train standing in the
    loop still faces the way it came in, so opposing trains are kept apart on a
    siding of capacity > 1 by the direction rows while they wait, as while they
    run. The whole siding (both halves and the waiting) is one resource of the
    link's capacity (paper: Iden(i, i') = Iden(i', j) = their union). Waiting in it
    takes at least two steps, one per half; a siding run in one step also has a
    direct arc from end to end (through it without stopping), or the model would
    run it slower than the file says (found by `mineplan score`: a valid 5-min
    siding run at 5-min steps had no model move). With train classes (`fwd`, `back`
    per class) the direct arc exists when some class runs the siding in one step;
    it takes every class its own whole-siding steps.
    """
    a_out, a_in, z_out, z_in = ends
    g = b.group(f"{link.id}~", link.capacity)
    pos = (km[link.from_] + km[link.to]) / 2
    ahead = b.place(f"{link.id}~>", "siding", None, link.id, g, True, pos, direction=+1)
    back_ = b.place(f"{link.id}~<", "siding", None, link.id, g, True, pos, direction=-1)
    r = b.resource(link.id, "siding", link.id, link.capacity)
    f1, f2 = zip(*(split_steps(max(2, f), 2) for f in fwd), strict=True)
    b1, b2 = zip(*(split_steps(max(2, x), 2) for x in back), strict=True)
    b.arc(a_out, ahead, f1, RUN, li, +1, (r,))
    b.arc(ahead, z_in, f2, RUN, li, +1, (r,))
    b.arc(z_out, back_, b2, RUN, li, -1, (r,))
    b.arc(back_, a_in, b1, RUN, li, -1, (r,))
    if min(fwd) < 2:
        b.arc(a_out, z_in, fwd, RUN, li, +1, (r,))
    if min(back) < 2:
        b.arc(z_out, a_in, back, RUN, li, -1, (r,))


def _add_passes(b: _Builder) -> None:
    """A train may pass a load-out that is not its stop without loading.

    Every run into a load-out's entry gets a twin that ends at its exit instead:
    the train runs through the loop (it stands in it at that instant, so the
    loop's capacity counts it) without the loader, and leaves from the exit. Only
    a leg that starts at the entry (it stopped there) loads; `expansion.py` keeps
    the loading arc for that leg alone.
    """
    exits = {i: b.index[f"{p.node}:out"] for i, p in enumerate(b.places) if p.kind == "loadout_in"}
    for u, v, n_steps, kind, link, direction, res in list(b.arcs):
        if kind == RUN and v in exits:
            b.arc(u, exits[v], n_steps, RUN, link, direction, res)
