"""A scenario's trains: their stops (with holds), classes and priorities (issue 21).

`Train` is one real train; a stop is a node id or a `Stop` with its hold; a
`TrainClass` says how fast a kind of train runs and loads and how much its delay
counts. `scenario.py` re-exports them; `Scenario.run_min`, `loading_min` and
`delay_factor` are the one reading of a train's own times.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Annotated, Any

from pydantic import Discriminator, Field, Tag

from .base import Id, NonNegative, _Frozen


class Stop(_Frozen):
    """A stop with a hold: the train may not leave it before `earliest_min` (a crew
    change, an inspection, a timetable slot) and stands there at least `dwell_min`
    minutes (a load-out's loading counts towards it)."""

    node: Id
    earliest_min: NonNegative | None = Field(
        default=None, description="The train may not leave this stop before this minute."
    )
    dwell_min: NonNegative = Field(
        default=0, description="Minimum minutes standing at this stop (loading counts)."
    )

    @property
    def holds(self) -> bool:
        return self.earliest_min is not None or self.dwell_min > 0


#: the tags of a stop's two forms; `_field_path` leaves them out of a field's name
_STOP_TAGS = ("node id", "stop object")


def _stop_form(value: Any) -> str:
    return _STOP_TAGS[1] if isinstance(value, dict | Stop) else _STOP_TAGS[0]


#: a stop: a node id, or an object with the node and its hold
StopEntry = Annotated[
    Annotated[Id, Tag(_STOP_TAGS[0])] | Annotated[Stop, Tag(_STOP_TAGS[1])],
    Discriminator(_stop_form),
]


class Train(_Frozen):
    """A real train: departs `depart_node` no earlier than `depart_min`, visits `stops`.

    A stop is a node id, or `{"node": ..., "earliest_min": ..., "dwell_min": ...}` for a
    stop with a hold; `stop_nodes` and `stop_rules` read both forms alike. `class`
    names one of the scenario's `train_classes` (its run, loading and delay weights);
    `priority` multiplies the train's late-departure, waiting and remaining-time terms.
    """

    id: Id
    depart_node: Id
    depart_min: NonNegative = 0
    stops: list[StopEntry] = Field(min_length=1)
    class_: Id | None = Field(
        default=None, alias="class", description="A train class id (train_classes); none: "
        "the links' own times."
    )  # fmt: skip
    priority: float = Field(
        default=1, gt=0, description="Weight factor on this train's late departure, "
        "waiting and remaining-time terms (2 = each of its minutes counts twice)."
    )  # fmt: skip

    @property
    def stop_nodes(self) -> list[str]:
        """The stops' node ids, in order."""
        return [_node_of(x) for x in self.stops]

    @property
    def stop_rules(self) -> list[Stop]:
        """Every stop as a `Stop` (a plain id: no hold)."""
        return [x if isinstance(x, Stop) else Stop(node=x) for x in self.stops]


def _node_of(stop: Any) -> Any:
    """A stop's node id, from either form (None where a lenient part failed)."""
    if isinstance(stop, Stop | SimpleNamespace):
        return getattr(stop, "node", None)
    return stop


class ClassLink(_Frozen):
    """A class's own run times on one link (a loaded train on the climb)."""

    link: Id
    run_min: float = Field(gt=0, description="Minutes from `from` to `to` for this class.")
    run_min_back: float | None = Field(
        default=None, gt=0, description="Minutes back; none: the same as run_min."
    )


class TrainClass(_Frozen):
    """A kind of train: how fast it runs and loads, and how much its delay counts.

    On a link the class runs `links`' own minutes where it names the link, else the
    link's minutes x `run_factor`; it loads in `loading_min` x `loading_factor`;
    `delay_weight` multiplies its trains' late-departure, waiting and remaining-time
    terms (with each train's `priority`).
    """

    id: Id
    run_factor: float = Field(default=1, gt=0, description="Run time x this on every link.")
    loading_factor: float = Field(default=1, gt=0, description="Loading time x this.")
    delay_weight: float = Field(
        default=1, gt=0, description="Weight factor on the class's delay terms."
    )
    links: list[ClassLink] = Field(
        default_factory=list, description="Per-link run times of this class."
    )
