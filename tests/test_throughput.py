"""The sweep-throughput benchmark's local Ray cluster: tried again when it does not start, one line
when it never does (:mod:`heavylift.studies.throughput`). No Ray process is started here: the
starts are stand-ins, what is checked is what is retried, stopped and reported."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

import heavylift.studies.throughput as throughput
from heavylift.studies.executor import RayStartError


def _failing(times, tmp_path):
    """A ``_start_cluster`` that fails ``times`` times as ``ray start`` does, then starts."""
    calls = []

    def start(ray_exe, nodes, port, ip):
        calls.append(nodes)
        if len(calls) <= times:
            raise subprocess.CalledProcessError(1, ["ray", "start"], stderr=b"...\nraylet failed to register\n")
        temp = tmp_path / f"cluster{len(calls)}"
        temp.mkdir()
        return str(temp), {}

    return start, calls


def test_a_cluster_that_fails_to_start_is_started_again_and_stopped_after(monkeypatch, tmp_path):
    stopped: list[str] = []
    start, calls = _failing(2, tmp_path)
    monkeypatch.setattr(throughput, "_start_cluster", start)
    monkeypatch.setattr(throughput, "_stop_cluster", stopped.append)
    failures: list[str] = []
    with throughput.local_ray_cluster(nodes=2, port=46999, attempts=3, pause_s=0.0, failures=failures) as address:
        assert address == f"{throughput.RAY_LOOPBACK}:46999"
        assert stopped == []
    assert calls == [2, 2, 2]
    assert failures == ["CalledProcessError (raylet failed to register)"] * 2
    assert [Path(p).name for p in stopped] == ["cluster3"]  # the one that started, once


def test_a_cluster_that_never_starts_is_one_line(monkeypatch, tmp_path):
    start, calls = _failing(5, tmp_path)
    monkeypatch.setattr(throughput, "_start_cluster", start)
    with pytest.raises(RayStartError) as caught, throughput.local_ray_cluster(nodes=2, attempts=2, pause_s=0.0):
        pytest.fail("a cluster that did not start was yielded")
    assert len(calls) == 2
    message = str(caught.value)
    assert "\n" not in message and "after 2 tries" in message and "raylet failed to register" in message


def test_the_report_says_skipped_and_why_when_the_cluster_never_starts(monkeypatch):
    pytest.importorskip("ray")  # in the dev group: plain `uv run pytest` has it
    tries = []

    def never(nodes, failures):
        tries.append(nodes)
        raise RayStartError("the local 2-node Ray cluster did not start after 3 tries (last: timed out)")

    monkeypatch.setattr(throughput, "local_ray_cluster", never)
    report = throughput.ray_cluster_throughput("pickup", runs=2, nodes=2, attempts=2)
    assert tries == [2, 2]
    assert report["nodes"] == 2 and "runs_per_minute" not in report
    assert report["skipped"].startswith("the local Ray cluster failed 2 times (last: RayStartError: ")
    assert "\n" not in report["skipped"]
    assert len(report["failed_tries"]) == 2
