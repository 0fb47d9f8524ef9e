"""Railway state -> the scenario of one cycle, [now - back, now + lookahead].

Every train still running becomes a train of the cycle scenario:

* not departed yet: itself, departing when it is ready (a late train's delay is
  known from its scheduled departure on);
* anywhere else: a **portal train**. It gets a private one-track station and a
  one-step link into its *anchor*, the hold point where its committed movements
  leave it; its first leg is that one-step run, forced to arrive exactly when the
  train is (or will be) there, and its real legs follow. Being a later leg, it may
  stand at the anchor and counts against the anchor's tracks or loop, which a
  train that merely "departs" there would not.

Committed movements are either **forced** (reproduced arc by arc in the model:
a booked hop or load not yet started, a loading in progress) or **reserved**
(the model cannot reproduce them: a run already under way, a run slowed beyond
its nominal time): the train's anchor is then their end, and every other train is
kept clear of the links, junction instants and loader they hold (the "freeze"
part, chosen over possession-like closures because it binds only the other
trains and needs no fake possession in the published plan).

The cycle starts `back` steps before `now` (at least one, more when a loading in
progress or done must be replayed on the loader in the past), so that portal
arrivals and those loadings fit; nothing else can move before `now`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ...model.network import steps
from ...model.scenario import Scenario, parse_scenario
from ...results.kpis import run_time_min
from ..state import Action, Move, RailwayState, TrainState
from .holds import anchor_stop, in_cycle


@dataclass
class Entry:
    """How one train appears in the cycle scenario (times in cycle steps)."""

    train: str
    kind: str  # pending | portal
    node: str  # pending: where it departs; portal: its anchor
    arrive: int  # pending: earliest start; portal: arrival at the anchor
    stops: list  # node ids, or `Stop`s with their holds in cycle minutes
    leg_offset: int  # shift leg = cycle leg + leg_offset (portal: legs >= 2)
    forced: list[tuple[int, Move]] = field(default_factory=list)  # (shift leg, move)
    free_at: int = 0  # end of the forced part
    ready: int = 0  # no free movement before this
    reserved: list[Action] = field(default_factory=list)
    start: int | None = None  # pending with a forced first hop: its start step
    #: (node, lo, hi): no other train may newly arrive at node during steps lo..hi (the
    #: train really arrives there at hi, after the model has finished its journey)
    held_arrivals: list[tuple[str, int, int]] = field(default_factory=list)
    #: pending: when it was due to leave (its scheduled departure, later once reported
    #: late; before `now` for a train overdue)
    due: int = 0

    @property
    def on_railway(self) -> bool:
        """Is the train on the line (or committed to leave)? Then no plan may drop it."""
        return self.kind == "portal" or bool(self.forced)

    def cycle_leg(self, shift_leg: int) -> int:
        return shift_leg - self.leg_offset


@dataclass
class CycleModel:
    """The cycle scenario, its time origin and each train's representation."""

    scenario: Scenario
    now: int
    back: int
    entries: dict[str, Entry]
    step_min: float
    #: trains committed past the plan's end: not planned, but what their reserved
    #: movements hold is kept clear all the same
    beyond: list[Entry] = field(default_factory=list)
    #: the shift's last step (absolute): a cycle whose plan reaches it plans the shift's end
    shift_end: int = 0

    @property
    def origin(self) -> int:
        return self.now - self.back

    def shift_leg(self, train: str, cycle_leg: int) -> int | None:
        """The shift leg a cycle leg stands for (None for a portal's own leg)."""
        e = self.entries[train]
        if e.kind == "portal" and cycle_leg == 1:
            return None
        return cycle_leg + e.leg_offset


def _shift(m: Move, d: int) -> Move:
    return Move(m.activity, m.resource, m.from_node, m.to_node, m.start - d, m.end - d)


def _loading(s: Scenario, train: str, node: str) -> int:
    """Steps train `train` loads at `node` (its class's loading time)."""
    return steps(s.loading_min(train, node), s.time_step_min)


def mappable(s: Scenario, a: Action, train: str) -> bool:
    """Can the step model reproduce this movement of `train` (runs at its class's time,
    loads at least its class's loading time)?"""
    g = s.time_step_min
    for m in a.moves:
        if m.activity == "load":
            if m.end - m.start < _loading(s, train, m.resource):
                return False
        elif (
            m.activity == "run"
            and s.link(m.resource).kind != "siding"
            and m.end - m.start != round(run_time_min(s, m.resource, m.from_node, train=train) / g)
        ):
            return False
    return True


def _next_stop(spec, ns: int, hops: list[Action]) -> int:
    for a in hops:
        if a.kind == "hop" and ns < len(spec.stop_nodes) and a.dest == spec.stop_nodes[ns]:
            ns += 1
    return ns


def _loop_trains(shift: Scenario, state: RailwayState) -> dict[str, tuple[list, list]]:
    """Per load-out: (trains loading now [(train, start)], trains loaded and standing)."""
    out: dict[str, tuple[list, list]] = {}
    for ts in state.trains.values():
        if ts.status == "loading" and ts.booked[0].start < state.now:
            out.setdefault(ts.node, ([], []))[0].append((ts.train, ts.booked[0].start))
        elif (
            ts.load is not None
            and ts.load[1] <= state.now
            and not (ts.booked and ts.booked[0].start < state.now)
            and shift.node(ts.node).kind == "loadout"
        ):
            out.setdefault(ts.node, ([], []))[1].append(ts.train)
    return out


def _slots(shift: Scenario, state: RailwayState) -> tuple[int, dict[str, int]]:
    """`back`, and where each loading in progress or done starts on the loader (abs steps)."""
    now = state.now
    back, start_of = 1, {}
    for node, (loading, loaded) in _loop_trains(shift, state).items():
        end = min([now, *[s for _, s in loading]])
        for tid, s in loading:
            start_of[tid] = s
        for tid in sorted(loaded):
            end -= _loading(shift, tid, node)
            start_of[tid] = end
        back = max(back, now - end + 1)
    return back, start_of


def _nominal(s: Scenario, a: Action, start: int, train: str) -> list[tuple[int, Move]]:
    """A slowed hop's twin the model can run: the same links, at the train's own times,
    from `start` (not before the hop's). It arrives early; the train is then kept
    standing there until it really arrives (`ready`), and what the hop really holds
    is reserved."""
    out, t = [], start
    for m in a.moves:
        if s.link(m.resource).kind == "siding":
            need = m.end - m.start  # a siding is left when planned (waiting inside)
        else:
            need = round(run_time_min(s, m.resource, m.from_node, train=train) / s.time_step_min)
        out.append((a.leg, Move(m.activity, m.resource, m.from_node, m.to_node, t, t + need)))
        t += need
    return out


def _clear(twin: list[tuple[int, Move]], closed: list, g: float, end: int) -> bool:
    """Does no move of the twin, as far as the plan reaches, meet a closure of its link?"""
    return not any(
        m.resource == link and m.start * g < b and min(m.end, end) * g > a
        for _, m in twin
        if m.start < end
        for link, a, b in closed
    )


def _twin(s: Scenario, a: Action, closed: list, end: int, train: str) -> list[tuple[int, Move]]:
    """The slowed hop's twin: from the hop's start if that keeps it clear of the
    closures, else from the first later start, up to the real arrival, that does (it
    then stands at the hop's origin first; the real train is slower on the way).
    A twin from the hop's start runs ahead of the real train, so it can reach a link
    inside a closure that the real train gets to only after it has ended."""
    first = _nominal(s, a, a.start, train)
    slack = a.end - first[-1][1].end  # how much later the real hop arrives
    for start in range(a.start, a.start + slack + 1):
        twin = first if start == a.start else _nominal(s, a, start, train)
        if _clear(twin, closed, s.time_step_min, end):
            return twin
    return first  # nothing clear (the real hop meets a closure too): as before


def _within(forced: list[tuple[int, Move]], end: int) -> tuple[list[tuple[int, Move]], int]:
    """Committed moves as far as the plan reaches: the one the plan's end cuts off is
    cut there (a run then enters no node), later ones are dropped; and the start of
    the first one dropped (0 if none): the train does not move in the plan before it."""
    kept, later = [], 0
    for leg, m in forced:
        if m.start >= end:
            later = later or m.start
            continue
        if m.end > end:
            to = None if m.activity == "run" else m.to_node
            m = Move(m.activity, m.resource, m.from_node, to, m.start, end)
        kept.append((leg, m))
    return kept, later


def _entry(
    shift: Scenario,
    ts: TrainState,
    now: int,
    origin: int,
    load_at: dict,
    plan_end: int,
    closed: list[tuple[str, float, float]],
) -> Entry | None:
    """How one train still running appears in the cycle ending at step `plan_end`
    (`closed`: the links closed, (link, start, end) in shift minutes)."""
    spec = next(t for t in shift.trains if t.id == ts.train)
    g = shift.time_step_min
    booked = list(ts.booked)
    cut = -1
    for i, a in enumerate(booked):
        # under way (the model cannot start it), or a load the model cannot reproduce
        if (a.kind == "hop" and a.start < now) or (
            a.kind == "load" and not mappable(shift, a, ts.train)
        ):
            cut = i
    reserved, forced_actions = booked[: cut + 1], booked[cut + 1 :]
    forced: list[tuple[int, Move]] = []
    reserved_loads: list[Action] = []
    if reserved:
        last = reserved[-1]
        node = last.dest if last.kind == "hop" else last.node
        arrive = last.end
        ns = _next_stop(spec, ts.next_stop, reserved)
        if node is None:
            # on a run the shift's end cuts off: never planned again, but what it
            # holds stays reserved (`CycleModel.beyond`: it arrives after the plan)
            d = origin
            held = [Action(a.kind, a.leg, a.node, [_shift(m, d) for m in a.moves])
                    for a in reserved]  # fmt: skip
            return Entry(ts.train, "portal", last.node, plan_end - d + 1, [], 0,
                         reserved=held, free_at=plan_end - d + 1)  # fmt: skip
    elif ts.since is None:  # not departed before now (its first hop may start now)
        ns, node, arrive = 0, spec.depart_node, max(ts.ready, now)
    else:
        node, ns = ts.node, ts.next_stop
        if ts.train in load_at:  # loading now, or loaded: replay the loading on the loader
            first = load_at[ts.train]
            if forced_actions and forced_actions[0].kind == "load":  # loading now
                end = forced_actions.pop(0).end
                forced.append((ns + 1, Move("load", node, node, node, first, end)))
            else:  # loaded, standing in the loop until it leaves
                end = first + _loading(shift, ts.train, node)
                forced.append((ns + 1, Move("load", node, node, node, first, end)))
                if now > end:
                    forced.append((ns + 1, Move("wait", node, node, node, end, now)))
            arrive = first
        else:
            arrive = now
    slowed: list[Action] = []
    for a in forced_actions:
        if mappable(shift, a, ts.train):
            forced += [(a.leg, m) for m in a.moves]
        else:  # a hop booked slower than the model runs (a slow run), not yet started
            forced += _twin(shift, a, closed, plan_end, ts.train)
            slowed.append(a)
    forced, later = _within(forced, plan_end)
    # a loading longer than the model's (slow): nobody else loads in the extra time
    for leg, m in forced:
        length = _loading(shift, ts.train, m.resource) if m.activity == "load" else 0
        if m.activity == "load" and m.end - m.start > length:
            extra = Move("load", m.resource, m.resource, m.resource, m.start + length, m.end)
            reserved_loads.append(Action("load", leg, m.resource, [extra]))
    # a train leaving its departure node now is still the pending train: as a portal
    # into a load-out it would have to load there before leaving
    kind = "pending" if ts.since is None and not reserved else "portal"
    d = origin
    later_stops = [in_cycle(x, d * g) for x in spec.stops[ns:]]
    if kind == "pending":
        stops = later_stops
    else:
        stops = [anchor_stop(spec, ts, reserved, node, ns, d, g), *later_stops]
    e = Entry(
        train=ts.train,
        kind=kind,
        node=node,
        arrive=arrive - d,
        stops=stops,
        leg_offset=0 if kind == "pending" else ns - 1,
        forced=[(leg, _shift(m, d)) for leg, m in forced],
        reserved=[
            Action(a.kind, a.leg, a.node, [_shift(m, d) for m in a.moves])
            for a in [*reserved, *reserved_loads, *slowed]
        ],
        ready=max(ts.ready, now, later, *[a.end for a in slowed]) - d,
        due=ts.ready - d,
    )
    ends = forced_actions and forced_actions[-1] in slowed
    if ends and _next_stop(spec, ns, forced_actions) == len(spec.stop_nodes):
        # the journey ends with it: in the model the train is home early, in fact it
        # arrives at its last stop only then; trains there now were checked against
        # that arrival by the interlocking, trains the plan would bring there were not
        e.held_arrivals.append((slowed[-1].dest, now - d, slowed[-1].end - d))
    e.free_at = max([e.arrive, *[m.end for _, m in e.forced]])
    if kind == "pending" and e.forced:
        e.start = e.forced[0][1].start
        e.arrive = e.start
    return e


def _finished(shift: Scenario, ts: TrainState, origin: int) -> Entry | None:
    """A train whose journey ended inside the cycle's window: it is at its last stop at
    that instant (a validator's visit is closed), so it arrives there as a portal."""
    if ts.finish is None or ts.finish <= origin:
        return None
    spec = next(t for t in shift.trains if t.id == ts.train)
    arrive = ts.finish - origin
    node = spec.stop_nodes[-1]
    return Entry(ts.train, "portal", node, arrive, [node], len(spec.stop_nodes) - 1,
                 free_at=arrive, ready=arrive)  # fmt: skip


def _portal(node: str, km: float, tid: str, g: float) -> tuple[dict, dict]:
    station = {"id": f"@{tid}", "kind": "station", "tracks": 1, "km": km}
    link = {"id": f"@{tid}>{node}", "from": f"@{tid}", "to": node, "run_min": g}
    return station, link


def build_cycle_model(
    shift: Scenario,
    state: RailwayState,
    lookahead: int,
    *,
    possessions: list[tuple[str, float, float]] = (),
    solver: dict | None = None,
) -> CycleModel:
    """The cycle scenario for `state` (lookahead in steps); extra possessions in minutes."""
    g, now = shift.time_step_min, state.now
    back, load_at = _slots(shift, state)
    origin = now - back
    n = min(back + lookahead, shift.n_steps - origin)  # nothing is planned past the shift
    data = shift.model_dump(by_alias=True)
    entries: dict[str, Entry] = {}
    beyond: list[Entry] = []
    trains = []
    closed = [(p.link, p.start_min, p.end_min) for p in shift.possessions]
    closed += list(state.closures) + list(state.extra_possessions) + list(possessions)
    for ts in state.trains.values():
        if ts.status == "done":
            e = _finished(shift, ts, origin)
        else:
            e = _entry(shift, ts, now, origin, load_at, origin + n, closed)
        if e is None:
            continue
        # a portal train arriving at the plan's very end still holds its track there
        if e.arrive > (n if e.kind == "portal" else n - 1):
            beyond.append(e)
            continue
        entries[e.train] = e
        spec = next(t for t in shift.trains if t.id == e.train)
        # the train's class and priority go with it: the cycle plans it in its own times
        own = {"priority": spec.priority, **({"class": spec.class_} if spec.class_ else {})}
        if e.kind == "pending":
            trains.append({"id": e.train, "depart_node": e.node, "depart_min": e.arrive * g,
                           "stops": e.stops, **own})  # fmt: skip
            continue
        station, link = _portal(e.node, shift.node(e.node).km, e.train, g)
        data["nodes"].append(station)
        data["links"].append(link)
        if spec.class_ is not None:  # a portal's link takes one step for every class
            cls = next(c for c in data["train_classes"] if c["id"] == spec.class_)
            cls["links"].append({"link": link["id"], "run_min": g})
        trains.append({"id": e.train, "depart_node": station["id"],
                       "depart_min": (e.arrive - 1) * g, "stops": e.stops, **own})  # fmt: skip
    data["possessions"] = [
        {"link": li, "start_min": max(0.0, a - origin * g), "end_min": b - origin * g}
        for li, a, b in closed
        if b - origin * g > 0 and a - origin * g < n * g
    ]
    data["trains"] = trains
    data["horizon_min"] = n * g
    data["name"] = f"{shift.name} — cycle at {now * g:g} min"
    data["solver"] = {**data.get("solver", {}), **(solver or {})}
    return CycleModel(
        parse_scenario(data, internal=True), now, back, entries, g, beyond, shift.n_steps
    )
