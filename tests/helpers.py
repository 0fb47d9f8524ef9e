"""Small helpers shared by the core tests."""

from __future__ import annotations

from pathlib import Path

from mineplan_core.model.scenario import Scenario, load_scenario

DATA = Path(__file__).parent / "data"
ROOT_DATA = Path(__file__).parent.parent / "data"


def tiny(name: str) -> Scenario:
    """A hand-checkable scenario from tests/data."""
    return load_scenario(DATA / f"{name}.json")


def paper_case(k: int) -> Scenario:
    return load_scenario(ROOT_DATA / f"paper_case{k}.json")


def runs(schedule, train: str):
    """The run rows of one train, in order."""
    rows = schedule[(schedule["train"] == train) & (schedule["activity"] == "run")]
    return rows.sort_values(["leg", "seq"]).reset_index(drop=True)


def replay_clean(scenario: Scenario, events: list, seed: int, settings):
    """Replay a shift and check it: every published plan (with what was executed before
    it) and the executed shift validate clean, the latter with the trains' statuses,
    every cycle reproduces the committed movements, and every cycle's outputs (why it
    waits, movement authorities) can be made.
    Returns the finished session."""
    from mineplan_core.online import parse_events, run_replay
    from mineplan_core.online.publish.authority import movement_authorities
    from mineplan_core.online.publish.explain import why_waits
    from mineplan_core.results.validate import validate

    session = run_replay(scenario, settings, events=parse_events(events), seed=seed)
    for rec in session.records:
        assert rec.outcome.validation.ok, (rec.cycle, rec.outcome.validation.summary())
        # every committed movement is reproduced in the cycle's model, none dropped
        assert not rec.outcome.notes.unforced, (rec.cycle, rec.outcome.notes.unforced)
        published = rec.outcome.published.schedule
        why_waits(scenario, published)
        movement_authorities(scenario, published, rec.now_min)
    executed = session.sim.executed()
    assert (executed["end_min"] <= scenario.plan_end_min + 1e-9).all()  # nothing past the end
    report = validate(session.sim.executed_scenario(), executed, session.sim.trains_table())
    assert report.ok, report.summary()
    return session
