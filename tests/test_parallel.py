"""The one process-pool map: order, in-process run, exceptions and the progress bar."""

from __future__ import annotations

import io
import os
import sys

import pytest

from terratrac.parallel import parallel_map, progress_bar, progress_enabled


class BoomError(Exception):
    pass


def _square(x: int) -> int:
    return x * x


def _pid(_: int) -> int:
    return os.getpid()


def _fail_on_three(x: int) -> int:
    if x == 3:
        raise BoomError(x)
    return x


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_results_come_back_in_the_order_of_the_items() -> None:
    items = list(range(23, 0, -1))  # chunks of 2 over 2 workers finish out of order
    assert parallel_map(_square, items, workers=2, chunksize=2) == [x * x for x in items]


def test_one_worker_equals_two_workers() -> None:
    items = list(range(40))
    assert parallel_map(_square, items, workers=1) == parallel_map(_square, items, workers=2)


def test_one_worker_runs_in_this_process_and_two_do_not() -> None:
    assert set(parallel_map(_pid, range(5), workers=1)) == {os.getpid()}
    assert os.getpid() not in parallel_map(_pid, range(8), workers=2)


def test_empty_input() -> None:
    assert parallel_map(_square, [], workers=2) == []


@pytest.mark.parametrize("workers", [1, 2])
def test_an_exception_in_a_task_reaches_the_caller(workers: int) -> None:
    with pytest.raises(BoomError):
        parallel_map(_fail_on_three, range(8), workers=workers)


def test_no_bar_when_stderr_is_not_a_terminal(capsys: pytest.CaptureFixture[str]) -> None:
    parallel_map(_square, range(5), progress=True, desc="demo")
    assert capsys.readouterr().err == ""
    assert not progress_enabled(True)  # captured stderr is not a terminal


def test_bar_only_when_asked_and_stderr_is_a_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    tty = _Terminal()
    monkeypatch.setattr(sys, "stderr", tty)
    parallel_map(_square, range(5), progress=False, desc="demo")
    assert tty.getvalue() == ""
    parallel_map(_square, range(5), progress=True, desc="demo")
    assert "demo" in tty.getvalue()
    assert "5/5" in tty.getvalue()


@pytest.mark.parametrize("workers", [0, -1, True, 1.5])
def test_bad_workers_are_refused(workers: object) -> None:
    with pytest.raises(ValueError, match="workers"):
        parallel_map(_square, range(3), workers=workers)  # type: ignore[arg-type]


def test_stream_bar_counts_only_on_a_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    # the bar of a stream of unknown length (terratrac estimate) follows the same rule
    with progress_bar(progress=True, desc="estimate") as bar:
        assert bar.disable  # pytest's stderr is not a terminal
    tty = _Terminal()
    monkeypatch.setattr(sys, "stderr", tty)
    with progress_bar(progress=True, desc="estimate", unit=" samples") as bar:
        bar.update(7)
    assert "estimate" in tty.getvalue()
    assert "7" in tty.getvalue()
