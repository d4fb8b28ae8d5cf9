"""Plot files drawn side by side: a small pool of processes forked once the data is ready.

Each plot is a job that draws one file (or a few) from data already in memory; the children are
forked from the drawing process, so they share its data, its imported matplotlib and its style,
and nothing is pickled but the names of the files drawn. The drawing process draws too (n workers:
itself and n - 1 children); each takes the next job nobody has taken, largest first (by their
panels), and the results are returned in the jobs' order, so the files and their order are the
same as drawn one after the other.

Ctrl-C: the children ignore it (SIGINT is blocked while they are forked, then ignored in them); the
drawing process stops them (SIGTERM), waits for them and raises KeyboardInterrupt, so that what was
drawn whole is kept (outputs.drawn_into) and no process is left behind. A job that fails in a child
is reported as one line (PlotError, naming the file and the error) once the other jobs are drawn;
an OSError (a full disk) as the OSError it is.

Background: the whole drawing in one forked process, begun as soon as a run's flight has ended,
so that it imports matplotlib and draws while the run writes its data (orchestrator/run.py).
"""
from __future__ import annotations

import errno
import json
import multiprocessing
import os
import signal
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .outputs import PlotError


@dataclass
class Job:
    """One plot: `draw()` writes it and returns the files written (none: nothing to draw)."""

    name: str  # the file it draws, as a failure names it
    draw: Callable[[], list[Path]]
    panels: int = 1  # the drawing's cost: jobs are handed out largest first


_JOBS: list[Job] = []  # the jobs of the pool being forked: the children find theirs by index


WORKERS_VARIABLE = "F16SIM_PLOT_WORKERS"  # processes drawing a run's plots; 1: one after the other


def cores() -> int:
    """The processor cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def plot_workers() -> int:
    """How many processes draw a run's plots: F16SIM_PLOT_WORKERS if set, else one per core, or
    one alone when other work already keeps every core busy (a load average, beside this
    process, of at least the cores): then a second process only adds what forking it costs."""
    value = os.environ.get(WORKERS_VARIABLE)
    if value is None or value.strip() == "":
        try:
            others = os.getloadavg()[0] - 1.0
        except OSError:
            others = 0.0
        return 1 if others >= cores() else cores()
    if not value.strip().isdigit() or int(value) < 1:
        raise PlotError(f"{WORKERS_VARIABLE}={value!r}: expected a whole number of processes, 1 or more")
    return int(value)


def _failure(job: Job, exc: Exception) -> tuple:
    if isinstance(exc, OSError):  # a full disk, a folder that cannot be written: said as the system says it
        return ("os", exc.errno, exc.strerror or str(exc), exc.filename)
    words = (str(exc).strip().splitlines() or [""])[0]
    return ("error", f"drawing {job.name} failed: {type(exc).__name__}{': ' + words if words else ''}")


def _draw(index: int) -> tuple[int, list[str], tuple | None]:
    job = _JOBS[index]
    try:
        return index, [str(p) for p in job.draw()], None
    except Exception as exc:  # reported by the drawing process, in one line
        return index, [], _failure(job, exc)


_QUEUE: list = []  # [the next place in the order (a shared counter), the jobs' order: largest first]


def _take_jobs(_worker: int = 0) -> list[tuple[int, list[str], tuple | None]]:
    """Jobs drawn one at a time, each the next one nobody has taken, until none is left."""
    counter, order = _QUEUE
    drew = []
    while True:
        with counter.get_lock():
            place = counter.value
            counter.value += 1
        if place >= len(order):
            return drew
        drew.append(_draw(order[place]))


def _child_start() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the drawing process's to act on
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the pool's terminate() ends a child at once
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


def draw_all(jobs: list[Job], workers: int = 1) -> list[Path]:
    """Every job drawn, by `workers` processes at most (1: here, one after the other); the files
    written, in the jobs' order. Raises PlotError (its `drawn`: the files the other jobs wrote)
    or the OSError of a full disk, after the other jobs are drawn."""
    workers = min(workers, len(jobs))
    if workers > 1 and (multiprocessing.current_process().daemon
                        or "fork" not in multiprocessing.get_all_start_methods()):
        workers = 1  # a daemonic process (a pool's worker) may not fork workers of its own
    outcomes: dict[int, tuple[list[str], tuple | None]] = {}
    if workers <= 1:
        _JOBS[:] = jobs
        try:
            for index in range(len(jobs)):
                _, files, failure = _draw(index)
                outcomes[index] = (files, failure)
        finally:
            _JOBS.clear()
    else:
        _JOBS[:] = jobs
        context = multiprocessing.get_context("fork")
        _QUEUE[:] = [context.Value("i", 0), sorted(range(len(jobs)), key=lambda i: -jobs[i].panels)]
        # Neither Ctrl-C nor a stop (SIGTERM) while the pool is being made: it is ended whole.
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
        try:
            pool = context.Pool(workers - 1, initializer=_child_start)  # and this process: one more
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)  # a Ctrl-C pressed meanwhile lands here
        try:
            theirs = pool.map_async(_take_jobs, range(workers - 1))
            drew = _take_jobs()
            for taken in theirs.get():
                drew += taken
            pool.close()
        except BaseException:
            pool.terminate()  # the children stop where they are; what they drew whole is kept
            raise
        finally:
            pool.join()
            _JOBS.clear()
            _QUEUE.clear()
        outcomes = {index: (files, failure) for index, files, failure in drew}
    drawn = [Path(f) for index in sorted(outcomes) for f in outcomes[index][0]]
    failures = [outcomes[i][1] for i in sorted(outcomes) if outcomes[i][1] is not None]
    for failure in failures:
        if failure[0] == "os":
            raise OSError(failure[1] or errno.EIO, failure[2], failure[3])
    if failures:
        more = f" (and {len(failures) - 1} more plot{'s' if len(failures) > 2 else ''} failed)" if len(failures) > 1 else ""
        error = PlotError(failures[0][1] + more)
        error.drawn = drawn
        raise error
    return drawn


def _stopped(signum, frame):
    raise KeyboardInterrupt  # SIGTERM from the process that started the drawing: stop the pool too


class Background:
    """`draw()` (write_plots into a folder) in a process forked now, while this one goes on (writes
    the data): the drawing imports matplotlib and draws beside it. wait() returns the files drawn
    (or raises what draw raised: PlotError with the files drawn, OSError); stop() ends it, its own
    children with it, and is what Ctrl-C in wait() does before raising KeyboardInterrupt. Ctrl-C is
    ignored in the drawing process (SIGINT blocked across the fork, then ignored)."""

    def __init__(self, draw: Callable[[], list[Path]]):
        read, write = os.pipe()
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            self.pid = os.fork()
        except BaseException:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
            os.close(read)
            os.close(write)
            raise
        if self.pid == 0:  # the drawing process: draws, says what it drew, and leaves without clean-up
            os.close(read)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, _stopped)
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
            try:
                message = {"drawn": [str(p) for p in draw()]}
            except PlotError as exc:
                message = {"error": str(exc), "drawn": [str(p) for p in exc.drawn]}
            except OSError as exc:
                message = {"os": [exc.errno, exc.strerror or str(exc), exc.filename]}
            except KeyboardInterrupt:
                message = {"stopped": True}
            except Exception as exc:
                message = {"error": _failure(Job("the plots", list), exc)[1], "drawn": []}
            try:
                os.write(write, json.dumps(message).encode())
            finally:
                os._exit(0)
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        os.close(write)
        self._read = read
        self._done = False

    def wait(self) -> list[Path]:
        try:
            chunks = []
            while chunk := os.read(self._read, 65536):
                chunks.append(chunk)
        except BaseException:
            self.stop()
            raise
        self._finish()
        message = json.loads(b"".join(chunks) or b'{"error": "the drawing process ended without a word", "drawn": []}')
        if "os" in message:
            raise OSError(message["os"][0] or errno.EIO, message["os"][1], message["os"][2])
        if "error" in message:
            error = PlotError(message["error"])
            error.drawn = [Path(p) for p in message["drawn"]]
            raise error
        if message.get("stopped"):
            raise KeyboardInterrupt
        return [Path(p) for p in message["drawn"]]

    def stop(self) -> None:
        """The drawing ended where it is (its pool with it); nothing is left running."""
        if not self._done:
            try:
                os.kill(self.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
            self._finish()

    def _finish(self) -> None:
        if not self._done:
            self._done = True
            os.close(self._read)
            while True:
                try:
                    os.waitpid(self.pid, 0)
                    break
                except ChildProcessError:
                    break
                except InterruptedError:
                    continue
