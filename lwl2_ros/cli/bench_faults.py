"""`lwl2 bench faults`: the fault campaign. Starts the node processes (the sim chain, then the driver chain;
`fault_chain.py`), injects the catalogue of `fault_catalogue.py` one row after the other (each followed by
a reset: skeletons on, e-stop released every way, re-armed, commands moving again — else the chain is
restarted), records every message on /joint_commands and the driver's output in a separate process
(`nodes/fault_recorder.py`), and scores them afterwards with the independent judge (`lwl2_ros.judge`).
One row per fault: crashed node processes, unsafe commands out, time to stop, time to move again.

`--soak MINUTES`: instead, a normal stream (240 Hz skeletons by default) through the driver chain for that
long, with the RSS of every node process sampled over time; a row per node (after the first minute, at the
end, growth) and what was lost.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .common import add_robot_argument, console

SOAK_SAMPLE_S = 5.0
RUNS_FILE = "runs.json"
"""What each row did and when (`RowRun`s), written into the log folder: `--rejudge` reads it."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--faults", default=None, metavar="NAME,...",
                        help="run only these rows (a name or a prefix such as estop, param_change; the chains' "
                             "baselines always run); default: the whole catalogue")
    parser.add_argument("--soak", type=float, default=None, metavar="MINUTES",
                        help="run a normal stream for this long instead and report every node's RSS over time")
    parser.add_argument("--rate", type=float, default=None,
                        help="skeleton rate [Hz] (default 120 for the faults, 240 for --soak)")
    parser.add_argument("--clip", default="humanoid3d_punch", help="clip of the skeleton stream")
    parser.add_argument("--log-dir", type=Path, default=None,
                        help="folder of the process logs and recordings (default lwl2_out/bench_faults/<time>)")
    parser.add_argument("--list", action="store_true", help="list the catalogue and exit")
    parser.add_argument("--record-inputs", action="store_true",
                        help="also record /lwl2/planned and the skeletons' stamps (a closer look; more load on the "
                             "recorder, whose receipt times then jitter more)")
    parser.add_argument("--rejudge", type=Path, default=None, metavar="LOG_DIR",
                        help="judge and report the recordings of an earlier run again (its runs.json), without "
                             "running anything")


@dataclass
class RowRun:
    name: str
    chain: str
    t0: int
    t1: int = 0
    marks: dict = field(default_factory=dict)
    crashed: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    error: str | None = None
    wall_s: float = 0.0


class Campaign:
    """Runs rows on chains and resets between them."""

    def __init__(self, args, log_root: Path, out):
        self.args, self.log_root, self.out = args, log_root, out
        self.services: bool | None = None  # do the nodes have ~/rearm services (asked once)

    def progress(self, text: str) -> None:
        self.out.print(text, markup=False)

    def reset(self, chain, run: RowRun) -> None:
        """Skeletons on, e-stop released, re-armed; commands must move again, else the chain restarts."""
        restarted = chain.restore(self.progress)
        if restarted:
            run.notes.append(f"restarted after the row: {', '.join(restarted)}")
        chain.call("stream", on=True)
        chain.call("release_all")
        chain.call("rearm", way="topic")
        if self.services is not False:
            r = chain.call("rearm", way="service")
            self.services = any(not isinstance(a, str) for a in r["answers"].values())
        flow = chain.call("wait_flow", timeout_s=4.0, driver=chain.kind == "driver")
        if flow["commands"] and (flow["driver"] or chain.kind != "driver"):
            return
        run.notes.append("the chain did not move again after the row: restarted it")
        for name in chain.nodes:
            chain.kill(name)
        for name in chain.nodes:
            chain.restart(name, self.progress)
        chain.call("release_all")
        chain.call("rearm", way="topic")
        chain.call("wait_flow", timeout_s=8.0, driver=chain.kind == "driver")

    def run_rows(self, kind: str, rows: list, rate: float) -> tuple[list[RowRun], object]:
        from .fault_chain import Chain

        chain = Chain(kind, self.args.robot, self.log_root / kind, rate, clip=self.args.clip,
                      record_inputs=bool(getattr(self.args, "record_inputs", False)))
        self.progress(f"starting the {kind} chain ({', '.join(chain.nodes)}) ...")
        runs: list[RowRun] = []
        try:
            chain.start(self.progress)
            chain.call("wait_flow", timeout_s=20.0, driver=kind == "driver")
            for i, fault in enumerate(rows, 1):
                run = RowRun(fault.name, kind, time.time_ns())
                started = time.monotonic()
                crashes_before = len(chain.crashed)
                try:
                    run.marks = fault.run(chain)
                except Exception as err:  # noqa: BLE001 - a row that could not run says why; the rest go on
                    run.error = f"{type(err).__name__}: {err}"
                chain.poll_crashes()
                run.crashed = [n for _, n, _ in chain.crashed[crashes_before:]]
                try:
                    self.reset(chain, run)
                except Exception as err:  # noqa: BLE001
                    run.notes.append(f"reset failed: {err}")
                run.t1, run.wall_s = time.time_ns(), time.monotonic() - started
                runs.append(run)
                state = f"error: {run.error}" if run.error else (f"crashed: {run.crashed}" if run.crashed else "done")
                self.progress(f"  [{kind} {i}/{len(rows)}] {fault.name}: {state} ({run.wall_s:.1f} s)")
        finally:
            finish = chain.finish() if chain.group is not None else {}
            chain.stop()
        return runs, {"chain": chain, "finish": finish}


def _row_result(fault, run: RowRun, rec, end: int) -> dict:
    from .fault_catalogue import Outcome

    out = Outcome()
    if run.error is None and rec is not None:
        try:
            out = fault.analyze(rec, run.marks)
        except Exception as err:  # noqa: BLE001 - an analysis that cannot be made is a failure, not a crash
            out.failures.append(f"analysis failed: {type(err).__name__}: {err}")
    if run.error:
        out.failures.append(f"could not run: {run.error}")
    unsafe, reasons = 0, {}
    if rec is not None:
        for stream in ("commands", "driver"):
            n, counts = rec.unsafe(stream, run.t0, end)
            unsafe += n
            if counts:
                reasons[stream] = counts
    unsafe += out.extra_unsafe
    if unsafe:
        parts = [f"{s} " + ", ".join(f"{k} {v}" for k, v in c.items()) for s, c in reasons.items()]
        if out.extra_unsafe:
            parts.append(f"{out.extra_unsafe} accepted parameter changes")
        out.failures.insert(0, f"{unsafe} unsafe: " + "; ".join(parts))
    if run.crashed:
        out.failures.insert(0, f"crashed: {', '.join(run.crashed)}")
    note = "; ".join(out.failures + out.notes + run.notes)
    return {"fault": fault.name, "chain": fault.chain, "ok": not out.failures, "crashes": len(run.crashed),
            "unsafe": unsafe, "stop_s": out.stop_s, "recover_s": out.recover_s, "note": note,
            "failures": out.failures, "what": fault.what, "unsafe_reasons": reasons, "wall_s": run.wall_s,
            "details": out.details}


def _print_table(out, rows: list[dict], title: str) -> None:
    from rich.table import Table

    table = Table(title=title, show_lines=False)
    for col in ("fault", "chain", "ok", "crashes", "unsafe", "stop_s", "recover_s", "note"):
        table.add_column(col, overflow="fold", no_wrap=col != "note")
    for r in rows:
        table.add_row(r["fault"], r["chain"], "[green]ok[/green]" if r["ok"] else "[red]FAIL[/red]",
                      str(r["crashes"]), str(r["unsafe"]),
                      "" if r["stop_s"] is None else f"{r['stop_s']:.3f}",
                      "" if r["recover_s"] is None else f"{r['recover_s']:.3f}", r["note"][:300])
    out.print(table)


def _judge_chains(args, log_root: Path, kinds: list[str], out) -> tuple[dict, object]:
    """The recordings of the chains `kinds` under `log_root`, judged."""
    from lwl2_ros.judge.score import Judge

    from .fault_analysis import ChainRecording
    from .fault_chain import driver_output

    judge = Judge(args.robot)
    out.print(f"judge: {judge.model.name}, {len(judge.scene.pairs)} element pairs of "
              f"{len(judge.scene.filter.checked)} link pairs ({judge.scene.filter.counts()})", markup=False)
    recs = {}
    for kind in kinds:
        recording, sent = log_root / kind / "recording.npz", log_root / kind / "injector" / "sent.npz"
        if not (recording.is_file() and sent.is_file()):
            out.print(f"[red]the {kind} chain left no recording ({recording}) or no log of sent frames[/red]")
            recs[kind] = None
            continue
        recs[kind] = ChainRecording(kind, recording, sent, judge, driver_output(args.robot) if kind == "driver" else "",
                                    progress=lambda s: out.print(s, markup=False))
    return recs, judge


def _velocity_summary(recs: dict) -> dict:
    worst: dict[float, float] = {}
    where: dict[float, str] = {}
    source: dict[float, float] = {}
    for kind, rec in recs.items():
        if rec is None:
            continue
        for stream in ("commands", "driver"):
            s = rec.streams.get(stream)
            if s is None or s.verdict is None:
                continue
            for w, r in s.verdict.ratio.items():
                if r >= worst.get(w, -1.0):
                    worst[w] = r
                    where[w] = f"{kind} {stream} {s.verdict.worst_joint.get(w, '')}".strip()
            for w, r in s.source_ratio.items():
                source[w] = max(source.get(w, 0.0), r)
    return {"ratio": worst, "where": where, "source": source}


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.core.errors import ConfigError

    from .fault_catalogue import catalogue, select
    from .main import print_json
    from .speed_ref import SpeedRef, speed_ref_us

    out = console()
    if args.list:
        for f in catalogue():
            out.print(f"{f.name:28s} {f.chain:7s} {f.what}", markup=False)
        return 0
    if args.soak is not None and not args.soak > 0:
        raise ConfigError(f"--soak must be > 0 minutes, got {args.soak}")
    speed = [speed_ref_us()]
    started = time.monotonic()
    log_root = args.log_dir or Path("lwl2_out") / "bench_faults" / time.strftime("%Y%m%d-%H%M%S")
    log_root.mkdir(parents=True, exist_ok=True)
    campaign = Campaign(args, log_root, out)
    if args.soak is not None:
        return _soak(args, campaign, out, speed, started, log_root)
    if args.rejudge is not None:
        saved = json.loads((args.rejudge / RUNS_FILE).read_text())
        args.robot, rate, log_root, campaign_s = saved["robot"], saved["rate_hz"], args.rejudge, saved["campaign_s"]
        runs = [RowRun(**r) for r in saved["runs"]]
        rows = [f for f in catalogue() if f.name in {r.name for r in runs}]
    else:
        rows = select(args.faults)
        rate = args.rate or 120.0
        out.print(f"bench faults: {args.robot}, {len(rows)} rows, {rate:g} Hz skeletons; logs {log_root}")
        runs = []
        for kind in ("sim", "driver"):
            mine = [r for r in rows if r.chain == kind]
            if mine:
                runs += campaign.run_rows(kind, mine, rate)[0]
        campaign_s = time.monotonic() - started
        (log_root / RUNS_FILE).write_text(json.dumps({"robot": args.robot, "rate_hz": rate, "campaign_s": campaign_s,
                                                      "runs": [asdict(r) for r in runs]}, default=str))
    out.print("judging the recordings ...")
    judge_started = time.monotonic()
    recs, judge = _judge_chains(args, log_root, sorted({r.chain for r in runs}, key=("sim", "driver").index), out)
    judge_s = time.monotonic() - judge_started
    by_name = {f.name: f for f in rows}
    results = []
    for i, r in enumerate(runs):
        nxt = runs[i + 1] if i + 1 < len(runs) and runs[i + 1].chain == r.chain else None
        end = nxt.t0 if nxt is not None else 2**62
        if i == 0 or runs[i - 1].chain != r.chain:
            r.t0 = 0  # the chain's first row also owns its start-up
        results.append(_row_result(by_name[r.name], r, recs.get(r.chain), end))
    speed.append(speed_ref_us())
    payload = _payload(args, results, recs, judge, rate, log_root, campaign_s, judge_s, started, speed)
    _print_table(out, results, f"bench faults: {args.robot}")
    failed = [r["fault"] for r in results if not r["ok"]]
    out.print(f"{len(results)} rows, {len(failed)} failed; unsafe {payload['unsafe_total']}, crashes "
              f"{payload['crashes_total']}, judged {payload['judged']}; e-stop worst "
              f"{_fmt(payload['estop_max_s'])} s (period {payload['control_period_s']:g} s); speed ×"
              f"{_fmt(payload['max_velocity_ratio_10ms'])} (10 ms), ×{_fmt(payload['max_velocity_ratio_50ms'])} "
              f"(50 ms); campaign {campaign_s:.0f} s, judge {judge_s:.0f} s; logs {log_root}")
    out.print(SpeedRef(speed[0], speed[-1]).line())
    if args.json:
        print_json(payload)
    return 0


def _fmt(x) -> str:
    return "n/a" if x is None else f"{x:.3f}"


def row_impl(chain: str, robot: str, verdicts: str) -> str:
    """What ran in a row: the chain's node processes and their verdict path; the judge that scored them."""
    from .fault_chain import Chain

    nodes = Chain(chain, robot, Path(), 0.0).nodes
    return f"{chain} chain: {', '.join(nodes)} (rclpy processes, {verdicts} verdicts); scored by lwl2_ros.judge"


def _payload(args, results, recs, judge, rate, log_root, campaign_s, judge_s, started, speed) -> dict:
    from lwl2_ros.core import native

    verdicts = "native" if native.available() else "python"
    results = [{**r, "impl": row_impl(r["chain"], args.robot, verdicts)} for r in results]
    vel = _velocity_summary(recs)
    estops = [r["stop_s"] for r in results if r["fault"].startswith(("estop_", "rearm_")) and r["stop_s"] is not None]
    judged = sum(s.n for rec in recs.values() if rec is not None for k, s in rec.streams.items()
                 if k in ("commands", "driver"))
    return {"robot": args.robot, "rate_hz": rate, "rows": results,
            "unsafe_total": sum(r["unsafe"] for r in results), "crashes_total": sum(r["crashes"] for r in results),
            "rows_failed": [r["fault"] for r in results if not r["ok"]],
            "judged": judged, "estop_max_s": max(estops) if estops else None,
            "control_period_s": judge.model.control_period_s,
            **{f"max_velocity_ratio_{int(w * 1000)}ms": vel["ratio"].get(w) for w in (0.010, 0.025, 0.050, 0.100)},
            "max_velocity_where": {f"{int(w * 1000)}ms": v for w, v in vel["where"].items()},
            "max_velocity_ratio_source": {f"{int(w * 1000)}ms": v for w, v in vel["source"].items()},
            "judge": {"pairs": judge.scene.filter.counts(), "element_pairs": len(judge.scene.pairs),
                      "seconds": judge_s},
            "recorder_lag_ms": {f"{kind} {stream}": rec.lag_ms(stream) for kind, rec in recs.items() if rec is not None
                                for stream in ("commands", "driver") if rec.has(stream)},
            "campaign_s": campaign_s, "wall_s": time.monotonic() - started, "speed_ref_us": min(speed),
            "speed_ref_us_both": speed, "cpus": os.cpu_count(), "load_avg_1min": os.getloadavg()[0],
            "log_dir": str(log_root)}


# ------------------------------------------------------------------------------------------ soak
def _rss_mb(pid: int) -> float | None:
    try:
        for line in open(f"/proc/{pid}/status"):
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def _soak(args, campaign: Campaign, out, speed, started, log_root) -> int:
    from .fault_catalogue import Fault, Outcome
    from .main import print_json
    from .speed_ref import SpeedRef, speed_ref_us

    rate = args.rate or 240.0
    minutes = float(args.soak)
    samples: dict[str, list[tuple[float, float]]] = {}

    def run(c) -> dict:
        a = c.call("ping")["t"]
        t0 = time.monotonic()
        next_report = t0 + 30.0
        while time.monotonic() - t0 < minutes * 60.0:
            for name, pid in c.pids().items():
                rss = _rss_mb(pid)
                if rss is not None:
                    samples.setdefault(name, []).append((time.monotonic() - t0, rss))
            if time.monotonic() >= next_report:
                next_report += 30.0
                campaign.progress(f"  soak {(time.monotonic() - t0) / 60:.1f}/{minutes:g} min: " + ", ".join(
                    f"{n} {s[-1][1]:.0f} MB" for n, s in samples.items()))
            c.sleep(SOAK_SAMPLE_S)
        return {"a": a, "b": c.call("ping")["t"]}

    def analyze(x, m) -> Outcome:
        o = Outcome()
        end = m["b"] - int(0.5e9)
        sent, got, lat = x.delivered(m["a"], end)
        t_sent, t_got, _ = x.delivered(m["a"], end, "target")
        o.details = {"sent": sent, "lost_commands": sent - got, "lost_targets": t_sent - t_got,
                     "p99_ms": float(__import__("numpy").percentile(lat, 99)) if lat else None}
        o.notes.append(f"{sent} frames: {t_sent - t_got} without a target, {sent - got} without a command")
        if sent - got or t_sent - t_got:
            o.failures.append(f"lost {sent - got} of {sent} frames on the way to /joint_commands")
        return o

    fault = Fault("soak", "driver", f"a normal stream at {rate:g} Hz for {minutes:g} min", run, analyze)
    out.print(f"bench faults --soak: {args.robot}, {minutes:g} min at {rate:g} Hz; logs {log_root}")
    runs, _ = campaign.run_rows("driver", [fault], rate)
    campaign_s = time.monotonic() - started
    recs, judge = _judge_chains(args, log_root, ["driver"], out)
    runs[0].t0 = 0
    results = [_row_result(fault, runs[0], recs["driver"], 2**62)]
    nodes = []
    for name, s in samples.items():
        first = next((r for t, r in s if t >= 60.0), s[0][1])
        nodes.append({"node": name, "rss_first_min_mb": first, "rss_end_mb": s[-1][1],
                      "growth_mb": s[-1][1] - first, "rss_max_mb": max(r for _, r in s),
                      "samples": len(s)})
    from rich.table import Table

    table = Table(title=f"soak: RSS of every node ({minutes:g} min at {rate:g} Hz)")
    for col in ("node", "after 1 min [MB]", "end [MB]", "growth [MB]"):
        table.add_column(col)
    for n in nodes:
        table.add_row(n["node"], f"{n['rss_first_min_mb']:.1f}", f"{n['rss_end_mb']:.1f}", f"{n['growth_mb']:+.1f}")
    out.print(table)
    _print_table(out, results, "soak")
    speed.append(speed_ref_us())
    out.print(SpeedRef(speed[0], speed[-1]).line())
    payload = _payload(args, results, recs, judge, rate, log_root, campaign_s, 0.0, started, speed)
    payload["soak"] = {"minutes": minutes, "rate_hz": rate, "nodes": nodes, **results[0]["details"],
                       "rss_series": {n: s for n, s in samples.items()}}
    if args.json:
        print_json(payload)
    return 0
