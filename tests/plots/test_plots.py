"""The plan figures: traces by type, count and data on hand-written schedules."""

from __future__ import annotations

from datetime import datetime
from itertools import combinations

import plotly.graph_objects as go

from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.network import build_place_network
from mineplan_core.model.scenario import Possession, load_scenario, parse_scenario
from mineplan_core.plots import (
    gantt_figure,
    network_map_figure,
    time_distance_figure,
    time_space_figure,
    train_colors,
)
from mineplan_core.plots.style import POSSESSION_COLOR, color_distance
from mineplan_core.plots.timedistance import km_positions
from mineplan_core.results.kpis import plan_kpis
from mineplan_core.solve import plan_scenario
from tests.helpers import CASE3_LOADED, MTEST01_LOADS, ROOT_DATA, paper_case, schedule_frame


def case2():
    """Paper case 2: Mtest01 A->B->G on the main line, Mtest02 G->B on the siding."""
    rows = [*MTEST01_LOADS[:2], ("Mtest02", 1, 1, "B-G-loop", "G", "B", 0, 10, "run")]
    return paper_case(2), schedule_frame(rows)


def case3_loaded():
    """Paper case 3: Mtest01 loads at G, Mtest02 waits 10 on the siding, Mtest03 cut off."""
    return paper_case(3), schedule_frame(CASE3_LOADED)


def with_possession(s, link="A-B", start=10, end=20):
    return s.model_copy(
        update={"possessions": [Possession(link=link, start_min=start, end_min=end)]}
    )


def traces(fig: go.Figure, meta: str) -> list:
    return [t for t in fig.data if t.meta == meta]


def points(trace) -> list[tuple]:
    return [(x, y) for x, y in zip(trace.x, trace.y, strict=True) if x is not None]


def test_train_colors_start_with_the_papers_green_blue_orange():
    """Mtest01..03 get green, blue, orange; further trains get distinct colours."""
    c = train_colors([f"T{i}" for i in range(12)])
    assert [c["T0"], c["T1"], c["T2"]] == ["#2ca02c", "#1f77b4", "#ff7f0e"]
    assert len(set(c.values())) == 12


def test_time_distance_has_one_main_trace_per_train_in_its_colour():
    """Exactly one meta='train' trace per train, named and grouped by train, in its colour."""
    s, sch = case3_loaded()
    fig = time_distance_figure(s, sch)
    main = traces(fig, "train")
    assert [t.name for t in main] == ["Mtest01", "Mtest02", "Mtest03"]
    colors = train_colors(["Mtest01", "Mtest02", "Mtest03"])
    assert all(t.line.color == colors[t.name] and t.legendgroup == t.name for t in main)
    others = [t for t in fig.data if t.meta in ("load", "wait")]
    assert others and all(not t.showlegend and t.legendgroup in colors for t in others)


def test_time_distance_main_trace_follows_schedule_times_and_km():
    """Main polylines go through (start, km(from)) and (end, km(to)) of every run row."""
    s, sch = case2()
    main = {t.name: t for t in traces(time_distance_figure(s, sch), "train")}
    assert points(main["Mtest01"]) == [(0, 0.0), (5, 3.0), (15, 9.0)]
    assert points(main["Mtest02"]) == [(0, 9.0), (10, 3.0)]


def test_time_distance_siding_wait_is_drawn_flat_at_mid_siding():
    """A siding run longer than its run time waits flat at mid-siding (km 6), in the
    passing-loop panel; the main line shows the train up to the loop and after it."""
    s, sch = case3_loaded()
    fig = time_distance_figure(s, sch)
    main = {t.name: t for t in traces(fig, "train")}
    loop = {t.name: t for t in traces(fig, "train_loop")}
    assert points(main["Mtest02"]) == [(0, 9.0), (5, 9.0), (25, 3.0)]
    assert points(loop["Mtest02"]) == [(5, 9.0), (10, 6.0), (20, 6.0), (25, 3.0)]
    assert points(loop["Mtest03"]) == [(5, 3.0), (10, 6.0), (20, 6.0)]
    waits = {(t.legendgroup, t.yaxis): points(t) for t in traces(fig, "wait")}
    assert waits[("Mtest02", "y2")] == [(10, 6.0), (20, 6.0)]  # on the loop
    assert waits[("Mtest02", "y")] == [(0, 9.0), (5, 9.0)]  # at G, before it


def _inside(poly, x, y) -> bool:
    xs, ys = [v for v in poly.x], [v for v in poly.y]
    return min(xs) < x < max(xs) and min(ys) < y < max(ys)


def test_a_train_on_the_loop_is_on_the_loop_and_a_possession_only_on_its_track():
    """Case 2 with the main B-G closed 0-15: Mtest02 runs the loop in the loop panel
    (its own y axis), the hatched block sits on the main-line panel only, and no
    train point lies inside it; closing the loop instead moves the block there."""
    s, sch = case2()
    fig = time_distance_figure(with_possession(s, link="B-G", start=0, end=15), sch)
    (poss,) = traces(fig, "possession")
    (loop,) = traces(fig, "train_loop")
    assert loop.name == "Mtest02" and loop.yaxis == "y2" and poss.yaxis == "y"
    on_main = [t for t in fig.data if t.yaxis in (None, "y") and t.meta in ("train", "wait")]
    for t in on_main:
        for x, y in points(t):
            if t.name == "Mtest01" and x >= 15:
                continue  # Mtest01 runs B-G after the possession
            assert not _inside(poss, x, y), (t.name, x, y)
    assert fig.layout.yaxis2.title.text == "Passing loops"
    closed_loop = time_distance_figure(with_possession(s, link="B-G-loop", start=0, end=15), sch)
    assert [t.yaxis for t in traces(closed_loop, "possession")] == ["y2"]
    assert not traces(time_distance_figure(load_scenario(ROOT_DATA / "paper_case1.json"), sch[:2]),
                      "train_loop")  # fmt: skip


def test_time_distance_loading_bar_at_the_loadout_km():
    """Loading is a thick meta='load' bar at G's km (9) over the load row's times."""
    s, sch = case3_loaded()
    fig = time_distance_figure(s, sch)
    (load,) = traces(fig, "load")
    assert load.legendgroup == "Mtest01" and load.name == "Mtest01 load"
    assert points(load) == [(15, 9.0), (20, 9.0)]
    main = next(t for t in traces(fig, "train") if t.name == "Mtest01")
    assert load.line.width > 2 * main.line.width


def test_time_distance_possession_is_a_hatched_rectangle_over_the_link():
    """A possession on A-B 10-20 is a filled, patterned rectangle over km 0-3."""
    s, sch = case2()
    fig = time_distance_figure(with_possession(s), sch)
    (poss,) = traces(fig, "possession")
    assert poss.fill == "toself" and poss.fillpattern.shape == "/"
    assert set(poss.x) == {10, 20} and set(poss.y) == {0.0, 3.0}


def test_time_distance_violation_marker_only_when_given():
    """A violation becomes a red X at its resource's place; none without violations."""
    s, sch = case2()
    assert not traces(time_distance_figure(s, sch), "violation")
    v = dict(kind="capacity", train="Mtest02", resource="B", start_min=10, end_min=10, message="m")
    (mark,) = traces(time_distance_figure(s, sch, violations=[v]), "violation")
    assert mark.marker.symbol == "x" and mark.marker.color.lower() in ("red", "#e00000")
    assert points(mark) == [(10, 3.0)]
    link_v = dict(v, resource="B-G-loop", start_min=0, end_min=10)
    (mark,) = traces(time_distance_figure(s, sch, violations=[link_v]), "violation")
    assert points(mark) == [(5, 6.0)]


def test_time_distance_opposing_violation_sits_where_the_trains_meet():
    """An opposing-trains violation on B-G is marked where the two lines cross (7.5, 4.5)."""
    s, sch = case2()
    sch.loc[2, "resource"] = "B-G"  # Mtest02 now runs the main line against Mtest01
    v = dict(kind="opposing_trains", train="Mtest01,Mtest02", resource="B-G")
    v |= dict(start_min=5, end_min=10, message="opposite directions")
    (mark,) = traces(time_distance_figure(s, sch, violations=[v]), "violation")
    assert points(mark) == [(7.5, 4.5)]


def test_time_distance_clock_axis_and_route():
    """shift_start turns x into clock times; a route lays nodes out along it."""
    s, sch = case2()
    start = datetime(2024, 5, 1, 6, 0)
    fig = time_distance_figure(s, sch, shift_start=start, route=["G", "B"])
    main = {t.name: t for t in traces(fig, "train")}
    assert main["Mtest02"].x[0] == start
    assert points(main["Mtest02"])[-1] == (datetime(2024, 5, 1, 6, 10), 3.0)
    at = datetime(2024, 5, 1, 6, 5), datetime(2024, 5, 1, 6, 15)
    assert points(main["Mtest01"]) == [(at[0], 3.0), (at[1], 9.0)]  # A is off the route
    fig = time_distance_figure(s, sch, route=["A", "B", "G"])
    assert list(fig.layout.yaxis.tickvals) == [0.0, 3.0, 9.0]


def test_route_with_a_turn_back_lays_out_travelled_distance():
    """A route whose km turns back (A, G, B) gets cumulative distance: 0, 9, 15."""
    s, _ = case2()
    assert km_positions(s, ["A", "G", "B"]) == {"A": 0.0, "G": 9.0, "B": 15.0}


def test_presentation_mode_is_bigger():
    """presentation=True draws thicker lines and a larger font."""
    s, sch = case2()
    normal, big = time_distance_figure(s, sch), time_distance_figure(s, sch, presentation=True)
    assert traces(big, "train")[0].line.width > traces(normal, "train")[0].line.width
    assert big.layout.font.size > normal.layout.font.size


def test_time_space_grid_has_every_place_at_every_instant():
    """The grid trace has places x (steps + 1) nodes, the arc trace ends inside the horizon."""
    s, sch = case2()
    fig = time_space_figure(s, sch)
    net = build_place_network(s)
    (grid,) = traces(fig, "grid")
    assert len(grid.x) == net.n_places * (s.n_steps + 1)
    (arcs,) = traces(fig, "arcs")
    ends = [x for i, x in enumerate(arcs.x) if i % 3 == 1]
    expected = sum(max(0, s.n_steps - int(d) + 1) for d in net.arc_steps)
    assert len(ends) == expected and max(ends) <= s.horizon_min


def test_time_space_train_paths_pass_the_expanded_places():
    """Mtest01 goes A, B, the B-G dummy node, G's entry; one meta='train' trace per train."""
    s, sch = case2()
    fig = time_space_figure(s, sch)
    labels = list(fig.layout.yaxis.ticktext)
    main = {t.name: t for t in traces(fig, "train")}
    assert set(main) == {"Mtest01", "Mtest02"}
    path = [(x, labels[y]) for x, y in points(main["Mtest01"])]
    assert path == [(0, "A"), (5, "B"), (10, "B-G (1/2 of the way)"), (15, "G arriving")]
    path = [(x, labels[y]) for x, y in points(main["Mtest02"])]
    assert path == [(0, "G loaded, leaving"), (5, "B-G-loop (middle, towards B)"), (10, "B")]


def test_time_space_siding_wait_stays_on_the_siding_node():
    """A long siding run waits on the siding place; a cut-off run ends there."""
    s, sch = case3_loaded()
    fig = time_space_figure(s, sch)
    labels = list(fig.layout.yaxis.ticktext)
    main = {t.name: [(x, labels[y]) for x, y in points(t)] for t in traces(fig, "train")}
    leave, middle = "G loaded, leaving", "B-G-loop (middle, towards B)"
    assert main["Mtest02"] == [(0, leave), (5, leave), (10, middle), (20, middle), (25, "B")]
    assert main["Mtest03"][-1] == (20, "B-G-loop (middle, towards G)")
    assert main["Mtest01"][-2:] == [(15, "G arriving"), (20, leave)]


def test_time_space_axes_read_in_plain_words_and_clock_times():
    """No model ids (`B-G#1`, `B-G-loop~`, `G:in`) on the axis or in the hover texts,
    and the time axis reads clock times from the shift start."""
    s, sch = case3_loaded()
    fig = time_space_figure(s, sch, shift_start=datetime(2024, 5, 1, 6, 0))
    words = list(fig.layout.yaxis.ticktext)
    hovers = [h for t in fig.data for h in (t.text or []) if h]
    for text in [*words, *hovers]:
        assert not any(mark in text for mark in ("#", "~", ":in", ":out")), text
    assert list(fig.layout.xaxis.ticktext)[:3] == ["06:00", "06:05", "06:10"]


def test_network_map_marks_kinds_and_closed_links():
    """Stations show tracks, the load-out is a square, the possessed link is red dashed."""
    s, _ = case2()
    fig = network_map_figure(with_possession(s, link="B-G-loop"))
    (station,) = traces(fig, "station")
    assert any("3 tracks" in t for t in station.text)
    (loadout,) = traces(fig, "loadout")
    assert loadout.marker.symbol == "square" and list(loadout.x) == [9.0]
    (closed,) = traces(fig, "closed")
    assert closed.line.dash == "dash"
    assert max(y for y in closed.y if y is not None) > 0  # the siding bulges beside B-G
    (main,) = traces(fig, "main")
    assert {y for y in main.y if y is not None} == {0.0}
    assert not traces(network_map_figure(s, closed_links=[]), "closed")


def test_network_map_puts_branches_in_their_own_lane():
    """The longest km path lies on y=0, a branch off a junction gets another lane."""
    s = parse_scenario(
        {
            "nodes": [
                {"id": "P", "kind": "station", "km": 0},
                {"id": "J", "kind": "junction", "km": 5},
                {"id": "G", "kind": "loadout", "loading_min": 5, "km": 12},
                {"id": "H", "kind": "loadout", "loading_min": 5, "km": 8},
            ],
            "links": [
                {"id": "P-J", "from": "P", "to": "J", "run_min": 5},
                {"id": "J-G", "from": "J", "to": "G", "run_min": 5},
                {"id": "J-H", "from": "J", "to": "H", "run_min": 5},
            ],
        }
    )
    fig = network_map_figure(s)
    (loadout,) = traces(fig, "loadout")
    y = dict(zip(loadout.x, loadout.y, strict=True))
    assert y[12.0] == 0 and y[8.0] != 0
    (junction,) = traces(fig, "junction")
    assert list(junction.y) == [0.0]


def test_gantt_bars_per_train_on_their_resources():
    """One bar trace per train; bars sit on the row's resource over its start..end."""
    s, sch = case3_loaded()
    fig = gantt_figure(with_possession(s), sch)
    bars = {t.name: t for t in traces(fig, "train")}
    assert set(bars) == {"Mtest01", "Mtest02", "Mtest03"}
    t1 = bars["Mtest01"]
    assert list(t1.y) == ["A-B", "B-G", "G"]
    assert list(t1.base) == [0, 5, 15] and list(t1.x) == [5, 10, 5]
    assert t1.marker.color == train_colors(["Mtest01"])["Mtest01"]
    assert list(t1.marker.pattern.shape) == ["", "", "x"]
    (poss,) = traces(fig, "possession")
    assert list(poss.y) == ["A-B"]
    assert "A" in fig.layout.yaxis.categoryarray  # idle resources stay on the axis


def test_gantt_clock_axis():
    """With a shift start the bars start at clock times and last milliseconds."""
    s, sch = case2()
    fig = gantt_figure(s, sch, shift_start=datetime(2024, 5, 1, 6))
    bar = next(t for t in traces(fig, "train") if t.name == "Mtest01")
    assert bar.base[1] == datetime(2024, 5, 1, 6, 5) and bar.x[1] == 10 * 60_000
    assert fig.layout.xaxis.type == "date"


def test_figures_and_kpis_of_a_solved_plan():
    """A solved paper case 3 draws one main trace per scheduled train in every figure,
    and the KPIs' status counts agree with the solver's summary."""
    s = load_scenario(ROOT_DATA / "paper_case3.json")
    result = plan_scenario(s)
    scheduled = set(result.schedule["train"])
    violations = result.validation.to_dict()["violations"]
    for fig in (
        time_distance_figure(s, result.schedule, violations=violations),
        time_space_figure(s, result.schedule),
        gantt_figure(s, result.schedule),
    ):
        assert sorted(t.name for t in traces(fig, "train")) == sorted(scheduled)
    assert traces(network_map_figure(s), "main")
    k = plan_kpis(s, result.schedule, result.trains)
    for key in ("trains_completed", "trains_cancelled", "trains_en_route"):
        assert k[key] == result.summary[key]


def shift30():
    """A generated 30-train shift (8 h, 3 passing loops, 2 load-outs) and a quick plan."""
    s = generate_scenario(trains=30, hours=8, step_min=2, loops=3, loadouts=2, seed=3)
    return s, plan_scenario(s, method="heuristic").schedule


def test_thirty_trains_get_thirty_clearly_different_colours():
    """Glasbey colours: 30 trains, 30 colours, no two alike, none a possession red or
    too pale for a white background."""
    colors = list(train_colors([f"T{i:02d}" for i in range(1, 31)]).values())
    assert len(set(colors)) == 30
    assert min(color_distance(a, b) for a, b in combinations(colors, 2)) >= 90
    assert min(color_distance(c, POSSESSION_COLOR) for c in colors) >= 90


def test_every_train_is_named_on_its_line_and_the_legend_sits_apart_from_the_title():
    """At 30 trains each line carries its train's name, and the legend is a column
    right of the plot (it cannot grow into the title above the plot)."""
    s, sch = shift30()
    fig = time_distance_figure(s, sch, shift_start=datetime(2024, 5, 1, 6))
    main = traces(fig, "train")
    assert len(main) == 30
    for t in main:
        assert t.name in list(t.text or []) and "text" in t.mode, t.name
    for f in (fig, gantt_figure(s, sch), time_space_figure(s, sch), network_map_figure(s)):
        legend, title = f.layout.legend, f.layout.title
        assert legend.orientation == "v" and legend.xanchor == "left" and legend.x >= 1
        assert title.yref == "container" and title.yanchor == "top"
        assert f.layout.margin.t >= 2 * title.font.size  # the title has its own band


def test_close_places_share_one_axis_label():
    """Places closer than 5 % of the line (X5 and the load-out G2 beside it) are
    labelled once together; every other place keeps its own label."""
    s, sch = shift30()
    fig = time_distance_figure(s, sch)
    vals, texts = list(fig.layout.yaxis.tickvals), list(fig.layout.yaxis.ticktext)
    shown = sorted(v for v, t in zip(vals, texts, strict=True) if t)
    span = max(vals) - min(vals)
    assert all(b - a >= 0.05 * span for a, b in zip(shown, shown[1:], strict=False))
    assert len(vals) == len(s.nodes)  # every place keeps its grid line
    joined = " ".join(texts)
    for n in s.nodes:
        assert f"<b>{n.id}</b>" in joined


def test_every_figure_keeps_its_traces_in_order_with_their_names_and_panels():
    """On paper case 3 with a loop possession and two violations, each figure draws
    exactly these traces, in this order, named so and on these panels (the figures'
    builders were cut into parts; their output must not move)."""
    s, sch = case3_loaded()
    s = with_possession(s, "B-G-loop", 2, 4)
    found = dict(kind="capacity", message="m")
    v = [
        dict(found, train="Mtest02", resource="B-G-loop", start_min=6, end_min=8),
        dict(found, train="Mtest01", resource="G", start_min=16, end_min=16),
    ]
    loop, main = "y2", "y"
    trains = [("train", f"Mtest0{k}", None) for k in (1, 2, 3)]
    # time-distance: each train's traces together, between the possession and the violations
    expected = {
        "time-distance": [
            ("possession", "Possession", loop),
            ("train", "Mtest01", main), ("load", "Mtest01 load", main),
            ("train", "Mtest02", main), ("train_loop", "Mtest02", loop),
            ("wait", "Mtest02 wait", main), ("wait", "Mtest02 wait", loop),
            ("train", "Mtest03", main), ("train_loop", "Mtest03", loop),
            ("wait", "Mtest03 wait", loop),
            ("violation", "Violation", main), ("violation", "Violation", loop),
        ],
        "time-space": [
            ("arcs", "Network arcs", None), ("grid", "Places × instants", None), *trains
        ],
        "gantt": [("possession", "Possession", None), *trains, ("axis", None, None)],
        "map": [
            ("main", "Main line", None),
            ("closed", "Closed by possession", None),
            ("link_labels", None, None),
            ("station", "Station", None),
            ("loadout", "Load-out", None),
        ],
    }  # fmt: skip
    figs = {
        "time-distance": time_distance_figure(s, sch, violations=v),
        "time-space": time_space_figure(s, sch),
        "gantt": gantt_figure(s, sch),
        "map": network_map_figure(s),
    }
    for name, fig in figs.items():
        assert [(t.meta, t.name, t.yaxis) for t in fig.data] == expected[name], name
    axes = figs["time-distance"].layout
    assert axes.yaxis.title.text == "Main line (km)"
    assert axes.yaxis2.title.text == "Passing loops"
    assert [a.text for a in axes.annotations] == ["B-G-loop (siding)", "horizon end"]
