"""Saving a sweep in the store, and reading a saved one back for display."""

from __future__ import annotations

from ..store import SavedExperiment, Store
from .params import Parameter
from .sweep import SweepResult


def save_sweep(
    store: Store, result: SweepResult, *, name: str, base_version_id: int | None = None
) -> int:
    """Save a sweep as an experiment (one transaction); returns its id.

    `base_version_id` names the stored version the base is; by default it is the
    newest identical saved version, or else the base is saved as a new scenario.
    """
    if base_version_id is None:
        found = store.find_version(result.base)
        ref = found or store.save_scenario(result.base)
        base_version_id = ref.version_id
    return store.save_experiment(
        name,
        base_version_id=base_version_id,
        params=[p.to_dict() for p in result.params],
        settings={**result.settings, "wall_s": result.wall_s},
        variants=result.outcomes,
    )


def saved_params(experiment: SavedExperiment) -> list[Parameter]:
    """The varied parameters of a saved experiment."""
    return [Parameter.from_dict(d) for d in experiment.params]
