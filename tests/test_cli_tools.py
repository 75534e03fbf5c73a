"""The `refuel` CLI: graph tools against a live talker, bag play with /clock, registry, bench."""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest
import refuel_msgs_py as msgs
from refuel_graph.testing import demo_env, pick_domain_id, spawn_demo, stop
from refuel_recording.bag_writer import offered_qos

from refuel_bringup import bench, cli
from refuel_recording import BagWriter

TIMEOUT_S = 60
TALKER_RATE_HZ = 20.0


def _refuel(
    env: dict[str, str], *args: str, timeout: float = TIMEOUT_S
) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "refuel_bringup", *args], env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def talker() -> tuple[dict[str, str], subprocess.Popen[str]]:
    domain = pick_domain_id()
    proc = spawn_demo("talker", ["-p", f"rate_hz:={TALKER_RATE_HZ}", "-p", "message:=cli"], domain)
    yield demo_env(domain), proc
    stop(proc)


def test_topic_and_node_list(talker: tuple[dict[str, str], subprocess.Popen[str]]) -> None:
    env, _ = talker
    listed = _refuel(env, "topic", "list", "-t")
    assert listed.returncode == 0, listed.stderr
    assert "/chatter [std_msgs/msg/String]" in listed.stdout.splitlines()
    nodes = _refuel(env, "node", "list")
    assert nodes.returncode == 0
    assert nodes.stdout.splitlines() == ["/talker"]  # the CLI's own hidden node is not listed
    everything = _refuel(env, "node", "list", "--all")
    assert any(n.startswith("/_refuel_node_") for n in everything.stdout.splitlines())


def test_topic_echo(talker: tuple[dict[str, str], subprocess.Popen[str]]) -> None:
    env, _ = talker
    proc = _refuel(env, "topic", "echo", "/chatter", "--count", "3")
    assert proc.returncode == 0, proc.stderr
    blocks = [b.strip() for b in proc.stdout.split("---") if b.strip()]
    assert len(blocks) == 3
    numbers = [int(b.removeprefix("data: cli ")) for b in blocks]
    assert numbers == [numbers[0], numbers[0] + 1, numbers[0] + 2]
    once = _refuel(env, "topic", "echo", "/chatter", "--once", "--json")
    assert json.loads(once.stdout.strip())["data"].startswith("cli ")
    missing = _refuel(env, "topic", "echo", "/nothing_here", "--wait-s", "1")
    assert missing.returncode == 1
    assert missing.stderr.strip() == "refuel topic: error: no publisher on /nothing_here after 1 s"


def test_bag_record_then_info(tmp_path: Path,
                              talker: tuple[dict[str, str], subprocess.Popen[str]]) -> None:
    env, _ = talker
    bag = tmp_path / "recorded"
    proc = _refuel(env, "bag", "record", "/chatter", "-o", str(bag), "--duration-s", "1.5",
                   "--compression", "lz4")
    assert proc.returncode == 0, proc.stderr
    info = _refuel(env, "bag", "info", str(bag), "--json")
    doc = json.loads(info.stdout)
    assert doc["verified"] and doc["compression"] == ["lz4"]
    (topic,) = doc["topics"]
    assert topic["topic"] == "/chatter" and topic["type"] == "std_msgs/msg/String"
    # 1.5 s of a 20 Hz talker, minus discovery at the start, plus the messages in flight
    # while the recorder stops.
    assert 10 <= topic["message_count"] <= 20 * 1.5 + 4
    assert topic["qos"] == "reliable, volatile, keep_last(10)"


def test_topic_hz(talker: tuple[dict[str, str], subprocess.Popen[str]]) -> None:
    env, _ = talker
    proc = _refuel(env, "topic", "hz", "/chatter", "--duration-s", "3")
    assert proc.returncode == 0, proc.stderr
    rates = [float(line.split(":")[1]) for line in proc.stdout.splitlines()
             if line.startswith("average rate:")]
    assert rates
    assert rates[-1] == pytest.approx(TALKER_RATE_HZ, rel=0.15)


def test_bag_play_republishes_with_clock(tmp_path: Path) -> None:
    domain = pick_domain_id()
    env = demo_env(domain)
    bag = tmp_path / "replay"
    string = msgs.get_class("std_msgs/msg/String")
    start_ns = 4_000_000_000
    period_ns = 50_000_000
    n = 20
    with BagWriter(bag) as b:
        b.add_topic("/chatter", "std_msgs/msg/String", offered_qos_profiles=[offered_qos()])
        for i in range(n):
            b.write("/chatter", msgs.serialize(string(data=f"bag {i}")), start_ns + i * period_ns)
    listener = spawn_demo("listener", ["-p", "report:=true", "-p", f"exit_after_count:={n}"],
                          domain)
    ticker = spawn_demo("ticker", ["-p", "use_sim_time:=true", "-p", "period_s:=0.1"], domain)
    try:
        time.sleep(1.0)
        t0 = time.monotonic()
        played = _refuel(env, "bag", "play", str(bag), "--rate", "2.0")
        wall = time.monotonic() - t0
        assert played.returncode == 0, played.stderr
        assert f"published {n} messages" in played.stderr
        rc, out, err = stop(listener, TIMEOUT_S)
    finally:
        _, ticks_out, _ = stop(ticker)
        stop(listener)
    report = json.loads(out.strip().splitlines()[-1])
    assert report["heard"] == [f"bag {i}" for i in range(n)]
    # /clock carried the bag time: the sim-time ticker ticked inside the recorded interval.
    ticks = [int(line.split()[1]) for line in ticks_out.splitlines() if line.startswith("TICK")]
    assert len(ticks) >= 5
    assert all(start_ns <= t <= start_ns + (n - 1) * period_ns for t in ticks)
    assert ticks == sorted(ticks)
    # --rate 2 halves the bag's 0.95 s (plus start-up and the subscriber wait).
    assert wall >= (n - 1) * period_ns / 1e9 / 2.0


def test_registry_errors_and_lazy_imports(capsys: pytest.CaptureFixture[str]) -> None:
    calls: list[str] = []

    def add(parser: argparse.ArgumentParser) -> None:
        parser.add_argument("what")

    def run(args: argparse.Namespace) -> int:
        calls.append(args.what)
        if args.what == "fail":
            raise cli.CliError("it failed", 3)
        if args.what == "crash":
            raise ZeroDivisionError("boom")
        return 0

    cli.register("unittest-cmd", add, run, help="a test command")
    assert "unittest-cmd" in cli.command_names()
    assert cli.main(["unittest-cmd", "ok"]) == 0
    assert cli.main(["unittest-cmd", "fail"]) == 3
    assert cli.main(["unittest-cmd", "crash"]) == 1
    assert cli.main(["unittest-cmd"]) == 2  # argparse usage error
    assert cli.main(["no-such-command"]) == 2
    assert calls == ["ok", "fail", "crash"]
    err = capsys.readouterr().err
    assert "refuel unittest-cmd: error: it failed" in err
    assert "internal error: ZeroDivisionError: boom" in err
    assert "Traceback" not in err
    probe = subprocess.run(
        [sys.executable, "-c",
         "import sys; from refuel_bringup import cli; cli.main(['--help'])\n"
         "print(sorted(m for m in sys.modules if m.startswith('refuel_bringup.commands.')))"],
        capture_output=True, text=True, timeout=TIMEOUT_S,
    )
    assert probe.stdout.strip().splitlines()[-1] == "[]"


def test_bench_framework(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                         capsys: pytest.CaptureFixture[str]) -> None:
    pkg = tmp_path / "fakebench"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("", "utf-8")
    (pkg / "good.py").write_text(
        "def run_benchmarks(quick):\n    return {'fake_ops_per_s': 1000.0 if quick else 10.0}\n",
        "utf-8",
    )
    (pkg / "nan.py").write_text(
        "def run_benchmarks(quick):\n    return {'fake_bad': float('nan')}\n", "utf-8"
    )
    (pkg / "raises.py").write_text(
        "def run_benchmarks(quick):\n    raise RuntimeError('bench broke')\n", "utf-8"
    )
    (pkg / "brokenimport.py").write_text("import no_such_dependency_xyz\n", "utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    outcomes = {
        o.module: o
        for o in bench.collect(True, ["fakebench.good", "fakebench.missing", "fakebench.nan",
                                      "fakebench.raises", "fakebench.brokenimport"],
                               progress=None)
    }
    assert outcomes["fakebench.good"].metrics == {"fake_ops_per_s": 1000.0}
    assert outcomes["fakebench.missing"].status is bench.BenchStatus.NOT_AVAILABLE
    for bad in ("fakebench.nan", "fakebench.raises", "fakebench.brokenimport"):
        assert outcomes[bad].status is bench.BenchStatus.FAILED, bad
    assert "bench broke" in outcomes["fakebench.raises"].error
    assert "no_such_dependency_xyz" in outcomes["fakebench.brokenimport"].error

    from refuel_bringup.commands import bench as bench_cmd

    monkeypatch.setattr(bench_cmd, "BENCHMARK_MODULES", ("fakebench.good", "fakebench.missing"))
    assert cli.main(["bench", "--json", "--quick"]) == 0
    captured = capsys.readouterr()
    figures = json.loads(captured.out)
    # The machine's load comes with the figures (refuel_bringup.bench.machine_load).
    assert {"machine_load_1min_start", "machine_load_1min_end", "machine_cpu_count"} <= set(figures)
    assert {k: v for k, v in figures.items() if not k.startswith("machine_")} == {
        "fake_ops_per_s": 1000.0
    }
    assert "fakebench.missing: not available" in captured.err
    assert cli.main(["bench"]) == 0
    assert "fakebench.missing: not available" in capsys.readouterr().out
    monkeypatch.setattr(bench_cmd, "BENCHMARK_MODULES", ("fakebench.good", "fakebench.raises"))
    assert cli.main(["bench", "--json"]) == 1
    captured = capsys.readouterr()
    figures = json.loads(captured.out)
    assert {k: v for k, v in figures.items() if not k.startswith("machine_")} == {
        "fake_ops_per_s": 10.0
    }
    assert "refuel bench: error: fakebench.raises" in captured.err


def test_recorder_benchmark_quick_has_no_loss() -> None:
    from refuel_recording import benchmarks

    metrics = benchmarks.run_benchmarks(quick=True)
    assert metrics["recorder_lost_msgs"] == 0.0
    assert all(math.isfinite(v) and v >= 0 for v in metrics.values())
    assert metrics["recorder_msgs_per_s"] > 0 and metrics["bag_write_msgs_per_s"] > 0


@pytest.mark.slow
def test_recorder_meets_throughput_target() -> None:
    """Issue 2 target: the recorder sustains >= 20,000 msgs/s with no loss (full run)."""
    from refuel_recording import benchmarks

    metrics = benchmarks.run_benchmarks(quick=False)
    assert metrics["recorder_lost_msgs"] == 0.0
    assert metrics["recorder_msgs_per_s"] >= 20_000
