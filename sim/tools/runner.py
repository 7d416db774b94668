"""The job runner that ``quadtrack bench`` and ``quadtrack sweep`` share: a typed job in, a typed result out.

A ``Job`` is one run (a scenario, its overrides, a seed, labels); ``run_job`` makes its ``JobResult`` (the metrics
contract, the run's seconds and, when asked, what the figures need) and never raises: a crash becomes a result
with ``"status": "error"``. An executor runs jobs and yields their results as they finish: ``LocalPool`` in worker
processes of this machine (also with one worker: a worker that exits, crashes or stops making progress costs its
run only, an ``error`` with the exit code, the signal or the stall as its reason), ``RayExecutor`` as Ray tasks on
a local Ray or a cluster (each run watched in its task, ``watched_run``). Both stop the same way: a ``StopFlag``
records the first SIGINT or SIGTERM, the executor keeps what already finished and ends what is in flight.
``run_all`` drives either one with a progress bar.

Ray is an optional extra, imported only when a ``RayExecutor`` starts. A local Ray listens on 127.0.0.1 only, keeps
token authentication on (a fresh token each time) and opens no dashboard; an address joins a running cluster.
"""

from __future__ import annotations

import importlib.util
import json
import multiprocessing as mp
import os
import secrets
import shutil
import signal
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from multiprocessing.connection import wait as wait_for
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

from quadtrack.errors import ConfigError

if TYPE_CHECKING:  # numpy and the figures' data types: not for --help
    from quadtrack.geometry import FloatArray
    from quadtrack.tools.figures import TopView

INSTALL_HINT = "{what} needs Ray, an optional extra: pip install -e '.[sweep]' (or pip install 'ray>=2.61,<3')"
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")  # one run per CPU: no BLAS threads
OBJECT_STORE_BYTES = 256 * 2**20  # results are small; Ray's default would claim 30 % of the free memory
# A run that reports no progress this long is killed (--run-timeout). A stepping run reports every second; its
# build (MuJoCo's model, the plugins' imports) takes seconds: only a run that hangs comes near it.
DEFAULT_RUN_TIMEOUT_S = 300.0

T = TypeVar("T")
R = TypeVar("R")


# -- jobs and results ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Job:
    """One run: a scenario file, its overrides, the trial's seed, and labels for the outputs. With ``text``, the
    run reads the scenario from that text (the file's content, carried to a machine without the file) and
    ``path`` only names it."""

    path: str
    overrides: tuple[str, ...]
    seed: int
    trial: int
    label: str
    rrd: str | None
    text: str | None = None


@dataclass(frozen=True, eq=False)
class RunTraces:
    """What the figures and the consistency column need of one run: control-step times (K,), the tracking-error
    norm over the steps it tracked (a landing run's until the landing began, as its metrics), the position NEES
    (K,) and the run's top view."""

    t: FloatArray
    norm: FloatArray
    nees: FloatArray
    top: TopView


@dataclass(frozen=True, eq=False)
class JobResult:
    """A finished job: its metrics (the JSON contract of ``quadtrack run --metrics``, one ``results.jsonl`` row),
    the seconds the run took (the worker's one-time imports not counted), its traces (when asked for and the run
    did not crash) and whether the worker running it was lost (Ray: a crash, out of memory)."""

    job: Job
    metrics: dict[str, Any]
    seconds: float
    traces: RunTraces | None = None
    lost: bool = False

    @property
    def status(self) -> str:
        return str(self.metrics["status"])


def failed(job: Job, reason: str, seconds: float, lost: bool = False) -> JobResult:
    """The result of a job that crashed (or whose worker died): ``"status": "error"``, the reason, null metrics."""
    from quadtrack.loop.metrics import Metrics

    return JobResult(job, Metrics.failed(job.label, job.seed, reason, seconds).to_dict(), seconds, lost=lost)


def run_job(job: Job, traces: bool = True, progress: Callable[[], None] | None = None) -> JobResult:
    """One run, its metrics and (``traces``) what the figures need. Never raises: failures become results.
    ``progress`` is called as the run goes (at least every second of wall time while it steps)."""
    from quadtrack.loop.flight import Flight, Recording
    from quadtrack.scenario import load_scenario

    t0 = time.perf_counter()
    try:
        scenario = load_scenario(job.path, list(job.overrides), job.seed, text=job.text)
        if progress is not None:
            progress()
        recording = None if job.rrd is None else Recording(Path(job.rrd), f"{job.label}-seed{job.seed}")
        flight = Flight(scenario, recording=recording, progress=progress)
        trace, outcome = flight.run()
        metrics = flight.metrics(trace, outcome, label=job.label, seed=job.seed, overrides=job.overrides)
    except Exception as exc:  # a bug in a run must not stop the suite: record it and go on
        return failed(job, f"{type(exc).__name__}: {exc}", time.perf_counter() - t0)
    seconds = time.perf_counter() - t0
    # a run that ended at its first step (a plugin that failed to import or build) has no curve to draw
    drawn = traces and trace.steps > 0
    return JobResult(job, metrics, seconds, run_traces(job, trace, 1.0 / scenario.rates_hz.camera) if drawn else None)


def run_traces(job: Job, trace: Any, camera_dt: float) -> RunTraces:
    """The error curve, the NEES and the top view (the frames applied, refused and lost) of a finished run."""
    import numpy as np

    from quadtrack.loop.metrics import position_nees, tracking_error, tracking_steps
    from quadtrack.tools.figures import TopView

    norm = np.linalg.norm(tracking_error(trace), axis=1)
    valid = trace.view("est_valid")
    accepted = np.array(trace.meas_accepted, dtype=bool)
    frames = np.array(trace.meas_z).reshape(-1, 4)
    expected = np.arange(0.0, trace.steps * trace.dt - 1e-9, camera_dt)
    got = np.round(np.array(trace.meas_t) / camera_dt).astype(int) if trace.meas_t else np.zeros(0, dtype=int)
    lost = np.setdiff1d(np.arange(expected.size), got)
    lost_steps = np.minimum(np.round(lost * camera_dt / trace.dt).astype(int), max(trace.steps - 1, 0))
    top = TopView(
        label=job.label,
        car=trace.view("car_pos").copy(),
        measurements=frames[accepted] if frames.size else frames,
        refused=frames[~accepted] if frames.size else frames,
        lost=trace.view("car_pos")[lost_steps].copy() if trace.steps else np.zeros((0, 3)),
        estimate=trace.view("est_pos")[valid].copy(),
        quad=trace.view("quad_pos").copy(),
        error=norm,
        seed=job.seed,
    )
    tracked = norm[: tracking_steps(trace, trace.landing)]  # after that the quad heads for the pad, not the offset
    return RunTraces(trace.view("t").copy(), tracked, position_nees(trace), top)


def single_threaded_math() -> None:
    """One BLAS thread in this process. The loop's matrices are small: a BLAS that spreads a product over every
    core only makes the workers of a pool fight over the cores (on 2 cores, 0.9 s a run instead of 0.57)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


def worker_init() -> None:
    """A local worker process: the parent handles Ctrl-C and SIGTERM and keeps what finished; one BLAS thread."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the parent's handler is inherited: the pool ends workers by it
    single_threaded_math()


def ray_task(job: Job, traces: bool, run_timeout_s: float | None = None) -> JobResult:
    """A Ray task: one run (the worker's one-time imports before the clock starts), watched (``watched_run``)."""
    import quadtrack.loop.flight  # noqa: F401  (MuJoCo and the rest, once per worker)

    single_threaded_math()
    return watched_run(job, traces, DEFAULT_RUN_TIMEOUT_S if run_timeout_s is None else run_timeout_s)


class RunStalled(Exception):
    """Raised into a run that made no progress for ``timeout_s`` (``watched_run``)."""

    timeout_s = DEFAULT_RUN_TIMEOUT_S

    def __str__(self) -> str:
        return stalled(self.timeout_s)


def watched_run(job: Job, traces: bool, timeout_s: float) -> JobResult:
    """``run_job`` in this thread, watched by another: a run that makes no progress for ``timeout_s`` gets
    ``RunStalled`` raised into it (a plugin stuck in Python code: its run ends with status error, that reason);
    one still stuck ``timeout_s`` later (inside C code) ends the process. For a Ray worker, where a fork of
    the worker is not safe (its threads' locks) and a forkserver would import Ray's worker script again."""
    import ctypes
    import threading

    beat = [time.monotonic()]
    done = threading.Event()
    target = threading.get_ident()
    raised = type("RunStalled", (RunStalled,), {"timeout_s": timeout_s})

    def progress() -> None:
        beat[0] = time.monotonic()

    def watch() -> None:
        while not done.wait(0.5):
            if time.monotonic() - beat[0] > timeout_s:
                ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(target), ctypes.py_object(raised))
                if not done.wait(timeout_s):
                    os._exit(70)  # stuck where no exception reaches: the process goes (Ray reports it lost)
                return

    watcher = threading.Thread(target=watch, name="quadtrack-run-watch", daemon=True)
    watcher.start()
    try:
        return run_job(job, traces, progress)
    finally:
        done.set()


# -- stopping ------------------------------------------------------------------------------------------------
class StopFlag:
    """A signal handler that records the first SIGINT or SIGTERM; the executors stop when it is set."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def __call__(self, signum: int, _frame: Any) -> None:
        if self.signum is None:
            self.signum = signum

    def install(self) -> dict[int, Any]:
        """Handle both signals (after ``ray.init``, which replaces SIGTERM's handler); the previous handlers."""
        return {s: signal.signal(s, self) for s in (signal.SIGINT, signal.SIGTERM)}


# -- executors -----------------------------------------------------------------------------------------------
class Executor(Protocol):
    """Runs jobs, yielding each result as it finishes, until done or ``stop`` is set (then what finished is
    yielded and the rest ended). ``workers`` runs go at once; ``where`` says where, for the user."""

    workers: int
    where: str

    def run(self, jobs: Sequence[Job], stop: StopFlag) -> Iterator[JobResult]: ...

    def close(self) -> None: ...


def _fork_context() -> Any:
    return mp.get_context("spawn" if sys.platform == "darwin" else "fork")


def parallel_map(function: Callable[[T], R], items: Sequence[T], workers: int) -> list[R]:
    """``function`` over ``items`` in ``workers`` local processes (in this process with one worker or item)."""
    if workers <= 1 or len(items) <= 1:
        return [function(item) for item in items]
    with _fork_context().Pool(min(workers, len(items)), initializer=worker_init) as pool:
        return pool.map(function, items)


def exit_reason(exitcode: int | None) -> str:
    """Why a worker process ended without a result: its signal (``killed by SIGSEGV``) or its exit code."""
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"its worker process was killed by {name}"
    return f"its worker process exited with code {exitcode} before the run ended"


def stalled(timeout_s: float) -> str:
    return f"no progress for {timeout_s:g} s (--run-timeout)"


@dataclass
class Worker:
    """One worker process of a ``LocalPool``, its end of the pipe, the time of its run's last progress
    (``beat``, ``time.monotonic`` in shared memory) and the job it runs."""

    process: Any
    conn: Any
    beat: Any
    job: Job | None = None
    started: float = 0.0


def die_with_parent() -> None:
    """On Linux, SIGKILL this process when its parent dies (a bench or a Ray worker killed): no run left behind."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    parent = os.getppid()
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # it died before the call
        os._exit(1)


def serve(conn: Any, beat: Any, traces: bool) -> None:
    """A worker process's life: a job in, its result out, until the pipe closes or brings None. The imports come
    first (MuJoCo and the rest, once): they are not a run's time, nor a stall."""
    die_with_parent()
    worker_init()
    import quadtrack.loop.flight  # noqa: F401

    def progress() -> None:
        beat.value = time.monotonic()

    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        progress()
        conn.send(run_job(job, traces, progress))


class LocalPool:
    """Worker processes on this machine (one process per worker, a pipe each; also with one worker, so that a run
    that exits, crashes or hangs cannot take the bench with it). A worker that dies makes its run an ``error``
    with the exit code or signal as the reason and is replaced; a run whose worker reports no progress for
    ``run_timeout_s`` (quadtrack.loop.closed_loop hands rows over at least every second) is killed and becomes an
    ``error`` too. A stop ends the workers: SIGTERM, then SIGKILL after ``grace_s``."""

    def __init__(
        self,
        workers: int,
        traces: bool = True,
        run_timeout_s: float | None = None,
        grace_s: float = 2.0,
    ) -> None:
        self.workers = max(1, workers)
        self.where = f"this machine ({self.workers} worker{'s' if self.workers != 1 else ''})"
        self.traces = traces
        self.run_timeout_s = DEFAULT_RUN_TIMEOUT_S if run_timeout_s is None else run_timeout_s
        self.grace_s = grace_s

    def _start(self, context: Any) -> Worker:
        mine, theirs = context.Pipe(duplex=True)
        beat = context.RawValue("d", 0.0)  # 0: still starting (its imports are no run's stall)
        process = context.Process(target=serve, args=(theirs, beat, self.traces), daemon=True)
        process.start()
        theirs.close()
        return Worker(process, mine, beat)

    def run(self, jobs: Sequence[Job], stop: StopFlag) -> Iterator[JobResult]:
        if not jobs:
            return
        context = _fork_context()
        queue = list(reversed(jobs))
        pool: list[Worker] = []
        try:
            for _ in range(min(self.workers, len(jobs))):
                pool.append(self._start(context))
            for worker in pool:
                self._give(worker, queue)
            while stop.signum is None:
                busy = [w for w in pool if w.job is not None]
                if not busy:
                    return
                waitables = [w.conn for w in busy] + [w.process.sentinel for w in busy]
                wait_for(waitables, timeout=0.2)
                for i, worker in enumerate(pool):
                    if worker.job is None or stop.signum is not None:
                        continue
                    result = self._collect(worker)
                    if result is None:
                        continue
                    if not worker.process.is_alive() or worker.conn.closed:
                        self._end([worker], grace_s=0.0)
                        worker = pool[i] = self._start(context)
                    self._give(worker, queue)
                    yield result
        finally:
            self._end(pool, self.grace_s)

    def _give(self, worker: Worker, queue: list[Job]) -> None:
        """The next job to an idle worker (none left: it stays idle)."""
        worker.job = None
        if queue:
            job = queue.pop()
            worker.started = time.monotonic()
            worker.conn.send(job)
            worker.job = job

    def _collect(self, worker: Worker) -> JobResult | None:
        """The worker's result if it has one; an error result if it died or stalled (it is killed then); else
        None (still running)."""
        job = worker.job
        assert job is not None
        now = time.monotonic()
        if worker.conn.poll():
            try:
                result: JobResult = worker.conn.recv()
                return result
            except Exception:  # it died while sending (EOF, a half message that does not unpickle)
                pass
            worker.conn.close()
            worker.process.join(timeout=5.0)
            return failed(job, exit_reason(worker.process.exitcode), now - worker.started)
        if not worker.process.is_alive():
            worker.process.join()
            worker.conn.close()
            return failed(job, exit_reason(worker.process.exitcode), now - worker.started)
        beat = worker.beat.value  # the worker's own clock of its run: set when it takes the job, then as it goes
        if beat > 0.0 and now - max(beat, worker.started) > self.run_timeout_s:
            worker.process.kill()
            worker.process.join()
            worker.conn.close()
            return failed(job, stalled(self.run_timeout_s), now - worker.started)
        return None

    @staticmethod
    def _end(pool: Sequence[Worker], grace_s: float) -> None:
        """End the workers: idle ones are told to go, busy ones get SIGTERM; whatever is still alive after
        ``grace_s`` gets SIGKILL."""
        for worker in pool:
            if worker.process.is_alive():
                if worker.job is None and not worker.conn.closed:
                    try:
                        worker.conn.send(None)
                    except OSError:
                        worker.process.terminate()
                else:
                    worker.process.terminate()
        deadline = time.monotonic() + grace_s
        for worker in pool:
            worker.process.join(timeout=max(0.0, deadline - time.monotonic()))
            if worker.process.is_alive():
                worker.process.kill()
                worker.process.join(timeout=5.0)
            if not worker.conn.closed:
                worker.conn.close()
            worker.job = None

    def close(self) -> None:
        return None


def execute(jobs: Sequence[Job], workers: int = 1, traces: bool = True) -> Iterator[JobResult]:
    """The jobs' results as they finish, in ``workers`` local processes (a script's use: no stop, no progress)."""
    return LocalPool(workers, traces).run(jobs, StopFlag())


def import_ray(address: str | None, what: str = "quadtrack sweep") -> Any:
    """Ray, imported with the environment its start needs: a local Ray (``address`` None) binds 127.0.0.1 only and
    gets a fresh auth token; joining a cluster takes the environment as it is (its token, and
    ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` for a cluster that listens on loopback only). A one-line error if
    Ray is not installed."""
    if importlib.util.find_spec("ray") is None:
        raise ConfigError(INSTALL_HINT.format(what=what))
    if address is None:
        os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"  # node IP 127.0.0.1: every server binds loopback
        os.environ["RAY_AUTH_MODE"] = "token"
        os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)  # a fresh one per start; nothing written to ~/.ray
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    for var in THREAD_VARS:
        os.environ.setdefault(var, "1")
    try:
        import ray
    except ImportError as exc:
        raise ConfigError(f"{INSTALL_HINT.format(what=what)} ({exc})") from None
    return ray


def first_line(exc: BaseException) -> str:
    """``Type: first line of the message``."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    return f"{type(exc).__name__}: {lines[0] if lines else ''}".rstrip(": ")


@dataclass
class RayExecutor:
    """Ray tasks, ``in_flight`` at a time, on a connected Ray (``start`` connects); a local Ray's temp dir goes
    when it closes, unless a worker died and its logs tell why."""

    ray: Any
    workers: int
    in_flight: int
    where: str
    temp_dir: Path | None
    traces: bool = True
    lost_workers: int = 0
    run_timeout_s: float | None = None

    @classmethod
    def start(
        cls,
        address: str | None,
        jobs: int | None,
        traces: bool = True,
        what: str = "quadtrack sweep",
        run_timeout_s: float | None = None,
    ) -> RayExecutor:
        """A local Ray with ``jobs`` CPUs (default: all), or the cluster at ``address`` (at most ``jobs`` at
        once). A ``ConfigError`` without Ray (naming ``what`` needs it) or when it cannot start or join."""
        ray = import_ray(address, what)
        if address is None:
            workers = jobs or os.cpu_count() or 1
            base = Path(tempfile.gettempdir())
            temp_dir = Path(tempfile.mkdtemp(prefix="qtray-", dir=base if len(str(base)) <= 40 else "/tmp"))
            try:
                ray.init(
                    address="local",
                    num_cpus=workers,
                    include_dashboard=False,
                    log_to_driver=False,
                    logging_level="warning",
                    object_store_memory=OBJECT_STORE_BYTES,
                    _temp_dir=str(temp_dir),
                )
            except BaseException as exc:  # Ctrl-C during the start too: no temp dir left behind
                shutil.rmtree(temp_dir, ignore_errors=True)
                if not isinstance(exc, Exception):
                    raise
                raise ConfigError(f"cannot start a local Ray: {first_line(exc)}") from None
            where = f"a local Ray on 127.0.0.1 ({workers} CPUs)"
            return cls(ray, workers, 2 * workers, where, temp_dir, traces, run_timeout_s=run_timeout_s)
        try:
            ray.init(
                address=address,
                log_to_driver=False,
                logging_level="warning",
                runtime_env={"env_vars": {var: "1" for var in THREAD_VARS}},
            )
        except Exception as exc:
            raise ConfigError(
                f"cannot join the Ray cluster: {first_line(exc)}", source=f"--address {address}"
            ) from None
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        workers = min(cpus, jobs) if jobs else cpus
        where = f"the Ray cluster at {address}"
        return cls(ray, workers, workers if jobs else 2 * workers, where, None, traces, run_timeout_s=run_timeout_s)

    def run(self, jobs: Sequence[Job], stop: StopFlag) -> Iterator[JobResult]:
        """Keep ``in_flight`` tasks going; on a stop, yield what already finished and cancel the rest (forced: a
        run inside MuJoCo would not see a soft cancel)."""
        ray = self.ray
        remote = ray.remote(num_cpus=1, max_retries=1)(ray_task)
        queue: Iterator[Job] = iter(jobs)
        pending: dict[Any, Job] = {}

        def fill() -> None:
            while stop.signum is None and len(pending) < self.in_flight and (job := next(queue, None)) is not None:
                pending[remote.remote(job, self.traces, self.run_timeout_s)] = job

        fill()
        while pending and stop.signum is None:
            done, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
            for ref in done:
                yield self._get(ref, pending.pop(ref))
            fill()
        if pending:
            done, rest = ray.wait(list(pending), num_returns=len(pending), timeout=0)
            for ref in done:
                yield self._get(ref, pending.pop(ref))
            for ref in rest:
                ray.cancel(ref, force=True)

    def _get(self, ref: Any, job: Job) -> JobResult:
        try:
            result: JobResult = self.ray.get(ref)
        except self.ray.exceptions.RayError as exc:  # the worker died (a crash, out of memory): an error, go on
            self.lost_workers += 1
            return failed(job, first_line(exc), 0.0, lost=True)
        return result

    def close(self) -> None:
        """Disconnect (a local Ray stops); its temp dir goes too, unless a worker died."""
        self.ray.shutdown()
        if self.temp_dir is not None and self.lost_workers:
            print(f"quadtrack: Ray's logs are kept in {self.temp_dir}", file=sys.stderr)
        elif self.temp_dir is not None:
            shutil.rmtree(self.temp_dir, ignore_errors=True)


def ray_address(address: str | None) -> str | None:
    """The cluster to join: ``--address``, else ``RAY_ADDRESS``, else None."""
    return address or os.environ.get("RAY_ADDRESS") or None


def run_all(executor: Executor, jobs: Sequence[Job], stop: StopFlag, record: Callable[[JobResult], str]) -> None:
    """Run the jobs on the executor with a progress bar (an ETA on a terminal; nothing in a log), ``record``ing
    each result as it finishes (it returns the bar's note on that run). SIGINT and SIGTERM set ``stop``: what
    finished is kept, the rest ended."""
    from tqdm import tqdm

    previous = stop.install()
    progress = tqdm(total=len(jobs), unit="run", dynamic_ncols=True, file=sys.stderr, disable=None)
    try:
        for result in executor.run(jobs, stop):
            progress.set_postfix_str(record(result), refresh=False)
            progress.update()
    finally:
        progress.close()
        for signum, handler in previous.items():
            signal.signal(signum, handler)


# -- results.jsonl -------------------------------------------------------------------------------------------
def read_results(path: Path, valid: Callable[[dict[str, Any]], Any] = lambda line: line) -> list[dict[str, Any]]:
    """The complete result lines of an earlier run (a line cut short by a crash, or one ``valid`` refuses with a
    KeyError, TypeError or ValueError, is not one)."""
    if not path.is_file():
        return []
    lines = []
    for raw in path.read_bytes().split(b"\n")[:-1]:
        try:
            line = json.loads(raw)
            valid(line)
        except (ValueError, KeyError, TypeError):
            continue
        lines.append(line)
    return lines


def open_results(path: Path, resume: bool) -> int:
    """``results.jsonl`` opened for appending (``resume``: after its last complete line; else emptied), with the
    umask's mode."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if resume and path.is_file():
        data = path.read_bytes()
        os.truncate(path, data.rfind(b"\n") + 1)  # drop a half line left by a crash
        return os.open(path, os.O_WRONLY | os.O_APPEND)
    return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_APPEND, 0o666)


def write_line(fd: int, line: dict[str, Any]) -> None:
    os.write(fd, (json.dumps(line) + "\n").encode())  # one complete line per write


def close_results(fd: int) -> None:
    os.fsync(fd)
    os.close(fd)
