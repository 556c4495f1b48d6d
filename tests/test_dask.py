"""The Dask backend (:mod:`ftceval.execution`): a sweep and a folder assessment on a
2-worker ``distributed.LocalCluster`` on the loopback interface give the same report as in
this process; a task that raises, or kills its worker, is reported and the others finish;
an unusable backend is a one-line error (exit 2), never a traceback."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from collections.abc import Iterator
from importlib.util import find_spec
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

import ftceval
import ftceval.execution
from ftceval.cli import app
from ftceval.execution import SERIAL, Backend, BackendError, Failure, open_runner
from ftceval.report.sweep import sweep_document
from ftceval.scenario import load_text
from ftceval.sweep import SeverityAxis, sweep_map, sweep_severity
from tests.test_input_robustness import TINY
from tests.test_sweep import INTEGRATOR

needs_distributed = pytest.mark.skipif(
    find_spec("distributed") is None,
    reason="distributed is not installed (pip install 'ftceval[dask]'; make install does)",
)
runner = CliRunner()
AXIS = SeverityAxis("weak", "u", "upper", 4.0, 0.0)


@pytest.fixture(scope="module")
def scheduler() -> Iterator[str]:
    """The address of a 2-worker LocalCluster; a worker that dies fails its task at once
    (no retries: the failure test stays fast)."""
    import cloudpickle
    import dask
    from distributed import LocalCluster

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers need not import tests
    with (
        dask.config.set(
            {
                "distributed.scheduler.allowed-failures": 0,
                "distributed.scheduler.worker-saturation": 1.0,
            }
        ),
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
    ):
        yield str(cluster.scheduler_address)


def _without_timings(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _without_timings(v) for k, v in value.items() if k != "seconds"}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


@needs_distributed
def test_a_sweep_and_a_map_on_a_cluster_equal_the_in_process_ones(scheduler: str) -> None:
    scenario = load_text(INTEGRATOR)
    cluster = Backend(dask=scheduler)
    here = sweep_severity(scenario, AXIS, 0.5, backend=SERIAL)
    there = sweep_severity(scenario, AXIS, 0.5, backend=cluster)
    assert [p.value for p in there.points] == [p.value for p in here.points]
    assert sweep_document(there, timings=False) == sweep_document(here, timings=False)
    values, steps = [4.0, 2.5, 1.0], [2, 5, 10]
    assert sweep_document(
        sweep_map(scenario, AXIS, values, steps, cluster), timings=False
    ) == sweep_document(sweep_map(scenario, AXIS, values, steps, SERIAL), timings=False)


@needs_distributed
def test_the_cli_runs_sweeps_and_folders_on_the_scheduler_of_the_environment(
    scheduler: str, tmp_path: Path
) -> None:
    path = tmp_path / "integrator.yaml"
    path.write_text(INTEGRATOR)
    for name in ("a", "b", "c"):
        (tmp_path / f"{name}.yaml").write_text(TINY.format(name=name))
    (tmp_path / "broken.yaml").write_text("name: x\nmodel: [\n")
    sweep = ["sweep", str(path), "--fault", "weak", "--input", "u", "--from", "4", "--to", "0"]
    for command in ([*sweep, "--resolution", "0.5"], ["assess", str(tmp_path)]):
        here = runner.invoke(app, [*command, "-f", "json"], env={"FTCEVAL_DASK_SCHEDULER": ""})
        there = runner.invoke(
            app, [*command, "-f", "json"], env={"FTCEVAL_DASK_SCHEDULER": scheduler}
        )
        assert here.exit_code == there.exit_code, there.output
        assert _without_timings(json.loads(there.stdout)) == _without_timings(
            json.loads(here.stdout)
        )
    statuses = [s["status"] for s in json.loads(there.stdout)["scenarios"]]
    assert statuses == ["ok", "ok", "error", "ok", "ok"]  # file order: a, b, broken, c, integrator
    both = runner.invoke(app, [*sweep, "--dask", scheduler, "--jobs", "2"])
    assert both.exit_code == 2 and "exclude each other" in both.output


def _fragile(item: int) -> int:
    """Raises at 3, kills its worker process at 5, else the square."""
    if item == 3:
        raise ArithmeticError("three is not allowed\nsecond line")
    if item == 5:
        os._exit(1)
    return item * item


@needs_distributed
def test_a_task_that_raises_or_kills_its_worker_is_reported_and_the_others_finish(
    scheduler: str,
) -> None:
    done: list[int] = []
    with open_runner(Backend(dask=scheduler)) as cluster:
        results = cluster.map(_fragile, list(range(8)), lambda i, _: done.append(i))
    assert sorted(done) == list(range(8))
    assert results[3] == Failure("ArithmeticError: three is not allowed")
    assert isinstance(results[5], Failure) and "KilledWorker" in results[5].error
    assert [r for i, r in enumerate(results) if i not in (3, 5)] == [0, 1, 4, 16, 36, 49]


@needs_distributed
def test_workers_that_run_another_ftceval_are_refused(
    scheduler: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(ftceval, "__version__", "0.0.0+other")  # here, not on the workers
    with (
        pytest.raises(BackendError, match=r"Dask workers run another ftceval than 0\.0\.0\+other"),
        open_runner(Backend(dask=scheduler)),
    ):
        pass


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@needs_distributed
def test_an_unreachable_scheduler_is_a_one_line_error_after_a_short_timeout(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(ftceval.execution, "CONNECT_TIMEOUT", 1.0)  # 5 s by default
    path = tmp_path / "integrator.yaml"
    path.write_text(INTEGRATOR)
    address = f"tcp://127.0.0.1:{_free_port()}"
    done = runner.invoke(app, ["assess", str(path), "--dask", address])
    assert done.exit_code == 2 and done.stdout == ""
    assert done.stderr == (
        f"ftceval: cannot reach the Dask scheduler at '{address}' within 1 s: "
        f"OSError: Timed out trying to connect to {address} after 1 s\n"
    )


def test_without_the_extra_dask_is_refused_with_the_install_command(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    path = tmp_path / "integrator.yaml"
    path.write_text(INTEGRATOR)
    sweep = ["sweep", str(path), "--fault", "weak", "--input", "u", "--from", "4", "--to", "0"]
    for command in (["assess", str(path)], sweep):
        done = runner.invoke(app, command, env={"FTCEVAL_DASK_SCHEDULER": "tcp://127.0.0.1:1"})
        assert done.exit_code == 2, done.output
        assert "pip install 'ftceval[dask]'" in done.output


def test_the_cli_starts_without_importing_dask() -> None:
    code = (
        "import sys, ftceval.cli, ftceval.sweep, ftceval.assess; "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
