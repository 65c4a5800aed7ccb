"""`lwl2 bench retarget`: the stage clock's accounting on a hand-driven clock, and the JSON's rows, stages and speed
reference on a shipped model. Presence and correctness, not timings."""

from __future__ import annotations

import contextlib
import io
import json
import types

import pytest

from lwl2_ros.cli.bench_retarget import IK_STAGES, OURS_STAGES, StageClock
from lwl2_ros.cli.main import main


class FakeClock:
    """A clock that moves only when told."""

    def __init__(self):
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_stage_clock_counts_each_stage_without_the_stages_inside_it():
    t = FakeClock()
    clock = StageClock(t)

    def inner():
        t.now += 2.0

    def outer():
        t.now += 1.0
        timed_inner()
        t.now += 3.0

    timed_inner, timed_outer = clock.wrap("inner", inner), clock.wrap("outer", outer)
    timed_outer()  # outside a frame: not counted
    assert t.now == 6.0 and clock.frames == []
    clock.begin()
    t.now += 0.5
    timed_outer()
    timed_inner()
    clock.end()
    assert clock.frames == [{"outer": 4.0, "inner": 4.0}] and clock.whole == [8.5]
    clock.begin()
    t.now += 1.0
    clock.lap()  # a frame without any stage
    t.now += 1.0
    clock.discard()
    assert clock.frames[1] == {} and clock.whole[1] == 1.0 and len(clock.frames) == 2
    clock.add("targets", [0.25, 0.75])
    assert clock.frames == [{"outer": 4.0, "inner": 4.0, "targets": 0.25}, {"targets": 0.75}]
    assert clock.whole == [8.75, 1.75]
    s = clock.summary(("outer", "inner", "targets", "never"))
    assert s["frames"] == 2 and s["mean_us"] == pytest.approx(5.25e6)
    assert s["stages_mean_us"] == pytest.approx({"outer": 2e6, "inner": 2e6, "targets": 0.5e6, "never": 0.0,
                                                 "other": 0.75e6})
    assert s["stages_share"] == {"outer": 0.5, "inner": 0.5, "targets": 1.0, "never": 0.0}


def test_stage_clock_instrument_puts_every_attribute_back():
    clock = StageClock(FakeClock())

    class Thing:
        def method(self) -> str:
            return "method"

    thing = Thing()
    frozen = types.SimpleNamespace(call=lambda: "call")  # stands for an object whose methods cannot be replaced
    holder = types.SimpleNamespace(engine=types.SimpleNamespace(run=lambda: "run", size=3))
    module = types.ModuleType("m")
    module.fn = lambda: "fn"
    original_engine, original_fn = holder.engine, module.fn
    with clock.instrument([(thing, "method", "a"), (holder, "engine", "b", "run"), (module, "fn", "c"),
                           (frozen, "call", "d")]):
        assert "method" in vars(thing) and holder.engine is not original_engine and holder.engine.size == 3
        clock.begin()
        assert (thing.method(), holder.engine.run(), module.fn(), frozen.call()) == ("method", "run", "fn", "call")
        clock.end()
    assert set(clock.frames[0]) == {"a", "b", "c", "d"}
    assert "method" not in vars(thing) and holder.engine is original_engine and module.fn is original_fn
    assert frozen.call() == "call"


def _bench(native: bool) -> tuple[dict, str]:
    """`lwl2 bench retarget --json` on one clip of the shipped Theo model: its JSON and its output."""
    out = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(out):
        if not native:
            mp.setenv("LWL2_NATIVE", "0")
        assert main(["bench", "retarget", "--robot", "theo", "--clips", "walk", "--repeat", "1", "--json"]) == 0
    text = out.getvalue()
    return json.loads(text.strip().splitlines()[-1]), text


@pytest.fixture(scope="module")
def native_run() -> tuple[dict, str]:
    return _bench(native=True)


def test_bench_retarget_rows_name_their_code_and_the_speed_reference(native_run):
    data, out = native_run
    assert [(r["name"], r["impl"]) for r in data["rows"]] == [("ours", "native"), ("ik", "python+pinocchio")]
    assert set(data["impls"]) >= {r["impl"] for r in data["rows"]} and data["impl"] == "native"
    assert isinstance(data["speed_ref_us"], float) and len(data["speed_ref_us_both"]) == 2
    assert "speed reference: sum(range(1000))" in out and "ours (native)" in out and "ik (python+pinocchio)" in out
    for key in ("frames", "p50_us", "p99_us", "max_us", "ik_p50_us"):
        assert isinstance(data[key], int | float) and not isinstance(data[key], bool), key


def test_bench_retarget_breaks_both_columns_into_stages_that_fit_in_the_whole(native_run):
    data, _ = native_run
    ours, ik = data["rows"]
    assert list(ours["stages_p50_us"]) == [*OURS_STAGES, "other"] and list(ik["stages_p50_us"]) == [*IK_STAGES, "other"]
    assert data["stages_p50_us"] == ours["stages_p50_us"] and data["ik_stages_p50_us"] == ik["stages_p50_us"]
    for row in (ours, ik):
        assert row["frames"] == data["frames"] == 39
        assert all(v >= 0 for v in row["stages_p50_us"].values())
        assert sum(v for s, v in row["stages_mean_us"].items() if s != "other") <= row["mean_us"] + 1e-6
        assert sum(row["stages_mean_us"].values()) == pytest.approx(row["mean_us"])
    # every frame built its targets, solved, was checked and scored; the streaming step encoded, searched, looked up
    # and sent a command on every frame
    assert {s: ik["stages_share"][s] for s in ("targets", "solve", "check", "error")} == dict.fromkeys(
        ("targets", "solve", "check", "error"), 1.0)
    assert 0 <= ik["stages_share"]["resolve"] <= 1
    assert {s: ours["stages_share"][s] for s in ("features", "encode", "knn", "lookup", "command")} == dict.fromkeys(
        ("features", "encode", "knn", "lookup", "command"), 1.0)
    assert data["ik_targets_max_abs_diff_m"] < 1e-9  # the per-frame targets are evaluate's


def test_bench_retarget_python_path_times_the_same_stages():
    from lwl2_ros.core.retarget import frame_retarget

    features = frame_retarget.frame_features
    data, out = _bench(native=False)
    assert data["impl"] == "python" and data["native"] is False and "ours (python)" in out
    assert data["rows"][0]["stages_share"]["features"] == 1.0
    assert frame_retarget.frame_features is features  # the instrumented function was put back
