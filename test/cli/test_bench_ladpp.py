"""`lwl2 bench ladpp --json` prints the contract fields (DESIGN §5) with sane values, and reuses its pose cache."""

from __future__ import annotations

import json

from lwl2_ros.cli.main import main

FIELDS = ("ours_s", "ours_peak_mb", "paper_s", "paper_peak_mb", "ours_min_dist", "random_min_dist",
          "exact_min_dist")


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def test_bench_ladpp_json(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("LWL2_CACHE_DIR", str(tmp_path))
    assert main(["bench", "ladpp", "--n", "3000", "--m", "200", "--json"]) == 0
    out = capsys.readouterr().out
    data = json.loads(out.strip().splitlines()[-1])
    for key in FIELDS:
        assert _is_number(data[key]), key
    assert "LA-DPP: select 200 of 3000" in out
    assert data["n"] == 3000 and data["m"] == 200 and data["feature_dim"] == 24
    assert data["ours_s"] > 0 and data["paper_s"] > 0 and data["ours_peak_mb"] > 0
    assert data["ours_min_dist"] >= 1.5 * data["random_min_dist"]
    assert data["exact_n"] == 3000 and data["exact_m"] == 200 and data["exact_match"] is True
    assert data["exact_min_dist"] == data["ours_subset_min_dist"] == data["ours_min_dist"]
    assert data["poses_cached"] is False and len(list(tmp_path.glob("feasible_theo_n3000_seed0_*.npy"))) == 1

    assert main(["bench", "ladpp", "--n", "3000", "--m", "200", "--repeat", "1", "--json"]) == 0
    again = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert again["poses_cached"] is True and again["poses_s"] == 0
    assert again["ours_min_dist"] == data["ours_min_dist"]


def test_bench_ladpp_rows_name_their_code_and_run_under_the_same_blas_threads(capsys, monkeypatch, tmp_path):
    from lwl2_ros.cli.bench_ladpp import blas_threads
    from lwl2_ros.core.data import ladpp

    monkeypatch.setenv("LWL2_CACHE_DIR", str(tmp_path))
    seen: dict[str, list[dict[str, int]]] = {"paper": [], "exact": []}

    def spy(name: str, fn):
        def wrapped(*args, **kwargs):
            seen[name].append(blas_threads())
            return fn(*args, **kwargs)
        return wrapped

    monkeypatch.setattr(ladpp, "paper_block_select", spy("paper", ladpp.paper_block_select))
    monkeypatch.setattr(ladpp, "greedy_select_full", spy("exact", ladpp.greedy_select_full))
    assert main(["bench", "ladpp", "--n", "800", "--m", "40", "--exact-n", "400", "--repeat", "2", "--json"]) == 0
    out = capsys.readouterr().out
    data = json.loads(out.strip().splitlines()[-1])
    rows = {r["name"]: r for r in data["rows"]}
    assert {k: r["impl"] for k, r in rows.items()} == {
        "ours": "numpy: ladpp_select", "paper": "numpy: paper_block_select", "random": "numpy: Generator.choice",
        "exact": "numpy: greedy_select_full", "ours_subset": "numpy: ladpp_select"}
    timed = [r for r in rows.values() if r["s"] is not None]
    assert len(timed) == 4 and {r["best_of"] for r in timed} == {data["best_of"]} == {2}
    assert {r["blas_threads"] for r in timed} == {"OpenBLAS 1 thread"} and set(data["blas_threads"].values()) == {1}
    assert len(seen["paper"]) == 3 and len(seen["exact"]) == 2  # 2 timed runs (+ the paper's traced one)
    assert all(set(threads.values()) == {1} for calls in seen.values() for threads in calls)
    assert blas_threads() == data["blas_threads_default"]  # restored after the bench
    assert isinstance(data["speed_ref_us"], float) and "speed reference: sum(range(1000))" in out
    assert "best of 2 runs, OpenBLAS 1 thread" in out


def test_bench_ladpp_bad_arguments(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("LWL2_CACHE_DIR", str(tmp_path))
    assert main(["bench", "ladpp", "--n", "100", "--m", "500"]) == 1
    assert "--m must be in [2, --n=100], got 500" in capsys.readouterr().err
    assert main(["bench", "ladpp", "--n", "100", "--m", "10", "--beta", "0"]) == 1
    assert "--beta must be a finite value > 0, got 0.0" in capsys.readouterr().err
