from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from golfer.cli.main import main
from golfer.constants import CURRENT_TIME_INDEX, NUM_STEPS, MapFeatureKind, ObjectType
from golfer.errors import ConfigError, DataError, MissingDependencyError
from golfer.scenario import Scenario
from golfer.sim import SimulationError, SimulationSummary, runner, simulate
from golfer.sim.network import RoadMap

from .conftest import needs_sumo


def _check_schema(s: Scenario, steps: int) -> None:
    assert s.num_steps == steps and s.tracks.num_steps == steps
    assert s.current_time_index == CURRENT_TIME_INDEX
    np.testing.assert_allclose(s.timestamps_seconds, np.arange(steps) * 0.1)
    t = s.tracks
    assert t.valid[s.sdc_track_index].all()
    assert t.object_types[s.sdc_track_index] == ObjectType.VEHICLE
    assert 1 <= len(s.tracks_to_predict) <= 8
    assert len(set(s.tracks_to_predict.tolist())) == len(s.tracks_to_predict)
    assert t.valid[s.tracks_to_predict, CURRENT_TIME_INDEX].all()
    if steps == NUM_STEPS:
        assert t.valid[s.tracks_to_predict, CURRENT_TIME_INDEX + 1 :].sum(axis=1).min() >= 40
    assert set(s.objects_of_interest.tolist()) <= set(t.ids.tolist())
    assert np.all(np.abs(t.heading[t.valid]) <= np.pi + 1e-6)
    m = s.map
    lane_ids = set(m.ids[m.kinds == MapFeatureKind.LANE].tolist())
    assert set(m.entry_lane_ids.values.tolist()) <= lane_ids
    assert set(m.exit_lane_ids.values.tolist()) <= lane_ids
    assert set(m.stop_sign_lane_ids.values.tolist()) <= lane_ids
    assert set(s.signals.lane_ids[s.signals.valid].tolist()) <= lane_ids
    assert (
        set(m.left_neighbors.values[:, 0].tolist()) | set(m.right_neighbors.values[:, 0].tolist())
        <= lane_ids
    )
    bounds = np.concatenate(
        [m.left_boundaries.values, m.right_boundaries.values, m.neighbor_boundaries.values]
    )
    assert set(bounds[:, 2].tolist()) <= set(m.ids.tolist())
    assert s.signals.num_steps == steps


@needs_sumo
def test_every_scenario_reads_back_and_passes_schema(
    simulated: tuple[SimulationSummary, list[Scenario]],
) -> None:
    summary, scenarios = simulated
    assert summary.num_scenarios == len(scenarios) == 24
    assert [p.name for p in summary.paths] == [
        "training.tfrecord-00000-of-00002",
        "training.tfrecord-00001-of-00002",
    ]
    assert len({s.scenario_id for s in scenarios}) == 24
    for s in scenarios:
        _check_schema(s, NUM_STEPS)


@needs_sumo
def test_small_run_has_all_agent_types_and_junction_types(
    simulated: tuple[SimulationSummary, list[Scenario]],
) -> None:
    summary, scenarios = simulated
    target_types = {int(s.tracks.object_types[i]) for s in scenarios for i in s.tracks_to_predict}
    assert target_types == {ObjectType.VEHICLE, ObjectType.PEDESTRIAN, ObjectType.CYCLIST}
    assert len(summary.junction_types) >= 3
    assert 0 < summary.targets_turning < summary.targets
    assert 0 < summary.targets_changing_lane < summary.targets
    kinds = {int(k) for s in scenarios for k in np.unique(s.map.kinds)}
    assert {
        int(k)
        for k in MapFeatureKind
        if k.name in ("LANE", "ROAD_LINE", "ROAD_EDGE", "STOP_SIGN", "CROSSWALK")
    } <= kinds
    assert any(s.signals.valid.any() for s in scenarios)
    assert "targets:" in summary.format()


@needs_sumo
def test_same_seed_same_bytes_for_any_worker_count(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(runner, "WINDOWS_PER_NETWORK", 3)
    one = simulate(tmp_path / "a", 5, seed=4, workers=1, progress=False)
    two = simulate(tmp_path / "b", 5, seed=4, workers=2, progress=False)
    assert len(one.paths) == len(two.paths) == 2
    for a, b in zip(one.paths, two.paths):
        assert a.read_bytes() == b.read_bytes()
    from golfer.io import read_scenarios

    other = simulate(tmp_path / "c", 1, seed=5, workers=1, progress=False)
    first = next(iter(read_scenarios(str(one.paths[0]))))
    different = next(iter(read_scenarios(str(other.paths[0]))))
    assert first.tracks.xy().shape != different.tracks.xy().shape or not np.array_equal(
        first.tracks.xy(), different.tracks.xy()
    )


@needs_sumo
def test_testing_split_keeps_the_history_only(tmp_path: Path) -> None:
    from golfer.io import read_scenarios

    summary = simulate(tmp_path, 4, split="testing", seed=2, progress=False)
    scenarios = list(read_scenarios([str(p) for p in summary.paths]))
    assert len(scenarios) == 4
    for s in scenarios:
        _check_schema(s, 11)


@needs_sumo
def test_unusable_windows_draw_another_network(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import golfer.sim.windows as windows

    real = windows.cut_window
    recordings: list[object] = []

    def first_network_fails(rec: object, *args: object, **kwargs: object) -> object:
        if not recordings:
            recordings.append(rec)
        return None if rec is recordings[0] else real(rec, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(runner, "PROCESS_PER_JOB", False)  # the patch lives here
    monkeypatch.setattr(windows, "cut_window", first_network_fails)
    summary = simulate(tmp_path, 3, seed=0, progress=False)
    assert summary.retries == 1 and summary.num_scenarios == 3

    monkeypatch.setattr(windows, "cut_window", lambda *a, **k: None)
    monkeypatch.setattr(runner, "MAX_ATTEMPTS", 2)
    with pytest.raises(SimulationError, match="no usable simulation"):
        simulate(tmp_path / "never", 3, seed=0, progress=False)
    assert not list((tmp_path / "never").iterdir())


@pytest.mark.parametrize("count", [0, -3])
def test_bad_count_is_a_data_error(tmp_path: Path, count: int) -> None:
    with pytest.raises(DataError, match="positive integer"):
        simulate(tmp_path, count)


def test_bad_split_and_workers(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="split must be one of training, validation, testing"):
        simulate(tmp_path, 1, split="train")
    with pytest.raises(DataError, match="workers"):
        simulate(tmp_path, 1, workers=0)


def test_unwritable_out_dir(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(DataError, match="cannot create output directory"):
        simulate(blocker / "out", 1)


def test_missing_sumo_is_one_clear_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from golfer.sim import _sumo

    monkeypatch.setitem(sys.modules, "sumo", None)
    monkeypatch.setitem(sys.modules, "libsumo", None)
    monkeypatch.delenv("SUMO_HOME", raising=False)
    _sumo.sumo_home.cache_clear()
    _sumo.binary.cache_clear()
    try:
        with pytest.raises(MissingDependencyError, match=r"pip install 'golfer\[sim\]'"):
            simulate(tmp_path, 1)
        assert main(["simulate", "--out", str(tmp_path), "--scenarios", "1"]) == 2
    finally:
        _sumo.sumo_home.cache_clear()
        _sumo.binary.cache_clear()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'golfer[sim]'" in err[0]


def test_cli_rejects_non_positive_count(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["simulate", "--out", "/tmp/unused", "--scenarios", "0"])
    assert exc.value.code == 2
    assert "positive integer" in capsys.readouterr().err


@needs_sumo
def test_cli_writes_and_summarises(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--out", str(tmp_path), "--scenarios", "2", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "scenarios: 2" in out and "training.tfrecord-00000-of-00001" in out
    assert (tmp_path / "training.tfrecord-00000-of-00001").stat().st_size > 0


def test_window_options_plan_shards_and_stride(tmp_path: Path) -> None:
    jobs = runner._plan(tmp_path, 25, "training", 0)
    assert [j.num_windows for j in jobs] == [10, 10, 5]
    assert {j.stride_steps for j in jobs} == {NUM_STEPS}  # non-overlapping by default
    jobs = runner._plan(tmp_path, 25, "training", 0, windows_per_network=20, window_stride_steps=30)
    assert [j.num_windows for j in jobs] == [20, 5]
    assert {j.stride_steps for j in jobs} == {30}
    with pytest.raises(DataError, match="window stride"):
        simulate(tmp_path, 5, window_stride_steps=0, progress=False)
    with pytest.raises(DataError, match="windows per network"):
        simulate(tmp_path, 5, windows_per_network=-1, progress=False)


@needs_sumo
def test_windows_start_every_stride_steps(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import golfer.sim.windows as windows

    real = windows.cut_window
    starts: list[int] = []

    def record(rec: object, road: object, start: int, *args: object, **kwargs: object) -> object:
        starts.append(start)
        if len(starts) == 2:  # one unusable window: the next start is tried, not skipped
            return None
        return real(rec, road, start, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(runner, "PROCESS_PER_JOB", False)  # the patch lives here
    monkeypatch.setattr(windows, "cut_window", record)
    summary = simulate(
        tmp_path,
        3,
        seed=3,
        windows_per_network=3,
        window_stride_steps=15,
        cars_per_window=1,
        progress=False,
    )
    assert summary.num_scenarios == 3
    assert starts[:4] == [0, 15, 30, 45]  # (another network follows if one more is unusable)


@needs_sumo
def test_the_spare_window_is_simulated_only_when_a_window_is_unusable(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import golfer.sim.windows as windows
    from golfer.sim.engine import Recording, truncate

    real = windows.cut_window
    seen: list[tuple[int, int]] = []
    recordings: list[Recording] = []
    unusable: set[int] = set()

    def record(rec: Recording, road: object, start: int, *args: object, **kwargs: object) -> object:
        seen.append((start, rec.num_steps))
        recordings.append(rec)
        if start in unusable:
            return None
        return real(rec, road, start, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(runner, "PROCESS_PER_JOB", False)  # the patch lives here
    monkeypatch.setattr(windows, "cut_window", record)
    options = {"seed": 3, "windows_per_network": 3, "window_stride_steps": 15}
    kwargs = {"cars_per_window": 1, "progress": False, **options}
    first = simulate(tmp_path / "a", 3, **kwargs)  # type: ignore[arg-type]
    # Three windows of 91 steps, 15 apart: 121 steps recorded, none for the spare.
    assert seen == [(0, 121), (15, 121), (30, 121)] and first.retries == 0
    seen.clear()
    unusable.add(15)
    second = simulate(tmp_path / "b", 3, **kwargs)  # type: ignore[arg-type]
    assert seen == [(0, 121), (15, 121), (30, 121), (45, 136)] and second.retries == 0
    # SUMO ran on from where the first recording ended: its 121 steps lead the longer one.
    short, longer = recordings[-2], truncate(recordings[-1], 121)
    for name in ("step_offsets", "obj", "x", "y", "heading", "speed", "lane", "signals"):
        np.testing.assert_array_equal(getattr(longer, name), getattr(short, name))


@needs_sumo
def test_cars_of_one_window_share_no_track(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import golfer.sim.windows as windows

    real = windows.cut_window
    cut: dict[int, list[set[int]]] = {}

    def record(rec: object, road: object, start: int, *args: object, **kwargs: object) -> object:
        out = real(rec, road, start, *args, **kwargs)  # type: ignore[arg-type]
        if out is not None:
            cut.setdefault(start, []).append(set(out[0].tracks.ids.tolist()))
        return out

    monkeypatch.setattr(runner, "PROCESS_PER_JOB", False)  # the patch lives here
    monkeypatch.setattr(windows, "cut_window", record)
    summary = simulate(tmp_path, 6, seed=0, windows_per_network=6, progress=False)
    assert summary.num_scenarios == 6
    assert any(len(ids) == 2 for ids in cut.values())  # two cars in one window of steps
    for ids in cut.values():
        assert all(a.isdisjoint(b) for k, a in enumerate(ids) for b in ids[k + 1 :])


def test_simulate_help_documents_the_window_options(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = capsys.readouterr().out
    assert "--windows-per-network" in text and "--window-stride" in text
    assert "--cars-per-window" in text
    assert "non-overlapping" in text


def test_small_networks_get_one_car_per_window(tmp_path: Path) -> None:
    from golfer_testing.maps import unconnected_map
    from golfer_testing.roads import bare_road

    def road(span_m: float) -> RoadMap:
        points = np.array([[0.0, 0.0, 0.0], [span_m, 0.0, 0.0]])
        return bare_road(
            unconnected_map(ids=[0], kinds=[MapFeatureKind.LANE], types=[2], points=[points])
        )

    job = runner._plan(tmp_path, 10, "training", 0)[0]
    assert job.cars_per_window == runner.CARS_PER_WINDOW == 2
    big, small = (
        runner.SHARED_WINDOW_MIN_DIAGONAL_M + 1.0,
        runner.SHARED_WINDOW_MIN_DIAGONAL_M - 1.0,
    )
    assert runner._cars_per_window(job, road(big)) == 2
    assert runner._cars_per_window(job, road(small)) == 1
    with pytest.raises(DataError, match="cars per window"):
        simulate(tmp_path, 5, cars_per_window=0, progress=False)


def test_road_simulation_scales_the_demand_it_writes_beside_the_network(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import contextlib
    import types
    from collections.abc import Iterator

    import golfer.sim.engine as engine
    import golfer.sim.traffic as traffic

    written: dict[str, object] = {}
    ran: dict[str, object] = {}

    def write_demand(path: Path, **kwargs: object) -> int:
        written.update(kwargs, path=path)
        return 0

    @contextlib.contextmanager
    def started(net: Path, routes: Path, road: object, **kwargs: object) -> Iterator[object]:
        ran.update(kwargs, net=net, routes=routes)
        yield types.SimpleNamespace(record=lambda record_s: ("recording", record_s))

    monkeypatch.setattr(runner, "demand_per_s", lambda road: (2.0, 0.5))
    monkeypatch.setattr(traffic, "write_demand", write_demand)
    monkeypatch.setattr(engine, "started", started)
    road = types.SimpleNamespace(
        vehicle_reach={}, bike_reach={}, walk_reach={}, kerb_lanes=(), vehicle_lane_m={"e": 1.0}
    )
    net = tmp_path / "net.net.xml"
    routes = (("e", "f"), ("g", "h"))
    with runner.road_simulation(
        net,
        road,  # type: ignore[arg-type]
        7,
        30.0,
        vehicle_scale=0.5,
        pedestrian_scale=0.1,
        through_routes=routes,
    ) as run:
        assert run.record(30.0) == ("recording", 30.0)
    assert written["path"] == ran["routes"] == tmp_path / "demand.rou.xml"
    assert written["vehicles_per_s"] == pytest.approx(1.0)
    assert written["pedestrians_per_s"] == pytest.approx(0.05)
    assert written["through_per_s"] == pytest.approx(0.5 * runner.THROUGH_PER_S)
    assert written["through_routes"] == routes
    assert written["vehicle_lane_m"] == {"e": 1.0}
    assert written["duration_s"] == pytest.approx(runner.WARMUP_S + 30.0)
    assert (written["seed"], ran["seed"]) == (7, 7)
    assert ran["warmup_s"] == runner.WARMUP_S


@needs_sumo
def test_network_seed_names_the_networks_a_run_draws(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # bench/sim_flow.py runs the networks of runner.network_seed: those a run draws.
    import golfer.sim.network as network

    real = network.draw_spec
    drawn: list[int] = []

    def spy(seed: int) -> object:
        drawn.append(seed)
        return real(seed)

    monkeypatch.setattr(runner, "PROCESS_PER_JOB", False)  # the patch lives here
    monkeypatch.setattr(network, "draw_spec", spy)
    simulate(tmp_path, 2, seed=5, windows_per_network=2, cars_per_window=1, progress=False)
    assert drawn == [runner.network_seed(5, "training", 0, a) for a in range(len(drawn))]
    assert runner.network_seed(5, "training", 0, 0) != runner.network_seed(5, "validation", 0, 0)


@needs_sumo
def test_a_jobs_bytes_do_not_depend_on_the_jobs_run_before_it(tmp_path: Path) -> None:
    # libsumo keeps state across simulations in one process: run in this process after jobs
    # 2-10 of this plan, job 11 came out other than alone (found in golfer demo's training
    # split, whose worker processes ran different jobs before it from run to run).
    import hashlib

    jobs = runner._plan(tmp_path / "a", 600, "training", 0, 25, 30)
    (tmp_path / "a").mkdir()
    list(runner.run_jobs(jobs[2:12], 1))
    after = hashlib.sha256(jobs[11].path.read_bytes()).hexdigest()
    alone = runner._plan(tmp_path / "b", 600, "training", 0, 25, 30)[11]
    (tmp_path / "b").mkdir()
    list(runner.run_jobs([alone], 1))
    assert hashlib.sha256(alone.path.read_bytes()).hexdigest() == after


@needs_sumo
def test_the_summary_counts_the_cpu_time_of_the_job_processes(
    simulated: tuple[SimulationSummary, list[Scenario]],
) -> None:
    # The jobs run in processes of their own; one worker keeps one core busy all along.
    summary, _ = simulated
    assert 0.5 * summary.seconds < summary.cpu_s < 2.0 * summary.seconds
