"""Idempotent tasks: a grid of independent computations, each writing its output atomically under a name derived
from a hash of its parameters and the code version, run serially or as a Dask task graph.

A ``Task`` is (kind, params, version) and its output path; ``run_tasks(tasks, fn, ...)`` skips every task whose
output exists (a finished task), runs ``fn(params, output)`` for the others (on a Dask client when given, else in
this process), retries a task that raised or whose worker died, and prints progress with an estimate of the time
left on stderr. ``fn`` must write ``output`` atomically (``atomic_write_bytes`` / ``atomic_write_text`` for a
file, ``atomic_folder`` for a folder), so that an output that exists is complete: a rerun skips what is done and
a killed run resumes where it stopped.

The names ``<kind>-<16 hex digits>`` are the first 64 bits of the SHA-256 of the canonical JSON of the
parameters and the version (``task_key``).
"""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import json
import math
import os
import shutil
import stat
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Optional

__all__ = ["Task", "RunStats", "task_key", "code_version", "atomic_write_bytes", "atomic_write_text",
           "atomic_folder", "run_tasks", "Progress"]


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


def task_key(kind: str, params: dict, version: str) -> str:
    """``<kind>-<hash>``: the first 16 hex digits of the SHA-256 of the canonical JSON of params and version."""
    h = hashlib.sha256(_canonical({"kind": kind, "params": params, "version": version}).encode()).hexdigest()
    return f"{kind}-{h[:16]}"


def code_version(*objects) -> str:
    """The package version and a hash of the source code of ``objects`` (modules, functions, classes): a task's
    results change name when the Python code computing them changes (the compiled library is not hashed)."""
    from . import __version__  # noqa: PLC0415
    h = hashlib.sha256()
    for obj in objects:
        try:
            h.update(inspect.getsource(obj).encode())
        except (OSError, TypeError):
            h.update(getattr(obj, "__qualname__", getattr(obj, "__name__", repr(obj))).encode())
    return f"{__version__}+{h.hexdigest()[:12]}"


@dataclass(frozen=True)
class Task:
    """One unit of work: its kind, its parameters (JSON values), the code version and where its output goes."""
    kind: str
    params: dict
    version: str
    output: Path

    @property
    def key(self) -> str:
        return task_key(self.kind, self.params, self.version)

    def done(self) -> bool:
        return self.output.exists()


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def check_output_target(path: str | os.PathLike, what: str = "output") -> None:
    """Raises ValueError when ``path`` exists and is not a regular file once symbolic links are followed (a device,
    a FIFO, a socket, a folder, a dangling link): the writers replace nothing else (the rule of the C++ tools'
    writer, modules/omni/tools/safe_output.hpp)."""
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            raise ValueError(f"{what} '{path}' is a symbolic link to nothing: only a regular file is replaced") from None
        return
    if not stat.S_ISREG(st.st_mode):
        kind = ("a folder" if stat.S_ISDIR(st.st_mode) else "a character device" if stat.S_ISCHR(st.st_mode) else
                "a block device" if stat.S_ISBLK(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode) else
                "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise ValueError(f"{what} '{path}' exists and is {kind}: only a regular file is replaced")


def atomic_write_bytes(path: str | os.PathLike, data: bytes, what: str = "output") -> Path:
    """Writes ``data`` to ``path`` completely or not at all: a temporary file in the same folder (an unpredictable
    name, created exclusively), fsync, then os.replace (and an fsync of the folder). A target that exists and is not
    a regular file is refused (check_output_target, before the write and again before the rename); ``what`` names
    the output in that message."""
    path = Path(path)
    check_output_target(path, what)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        check_output_target(path, what)  # it may have been replaced while the file was written
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    _fsync_dir(path.parent)
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


@contextlib.contextmanager
def atomic_folder(path: str | os.PathLike):
    """Yields a temporary folder beside ``path``; when the block ends without an exception, every file in it is
    fsynced and the folder renamed to ``path`` (which must not exist); otherwise it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    try:
        yield tmp
        for root, _, files in os.walk(tmp):
            for name in files:
                with open(os.path.join(root, name), "rb") as f:
                    os.fsync(f.fileno())
            _fsync_dir(Path(root))
        try:
            os.rename(tmp, path)
        except OSError:
            if path.exists():  # another run finished the same task first: its output is as good as ours
                shutil.rmtree(tmp, ignore_errors=True)
            else:
                raise
        _fsync_dir(path.parent)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@dataclass
class RunStats:
    """What run_tasks did: tasks found finished, computed now, and failed (key -> error message)."""
    total: int = 0
    skipped: int = 0
    computed: int = 0
    failed: dict = field(default_factory=dict)
    seconds: float = 0.0



def report(name: str, stats: RunStats, written, done: str = "task(s) computed") -> int:
    """The closing lines of a run on stderr (what was computed, skipped and failed, and the files written); the
    command's exit code: 1 when a task failed (a rerun of the same command retries them), 0 otherwise."""
    print(f"{name}: {stats.computed} {done}, {stats.skipped} finished earlier, {len(stats.failed)} failed, "
          f"{stats.seconds:.1f} s; wrote " + ", ".join(str(w) for w in written), file=sys.stderr)
    if stats.failed:
        print(f"{name}: {len(stats.failed)} task(s) failed; rerun the same command to retry them", file=sys.stderr)
        return 1
    return 0

def _duration(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    s = int(round(s))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class Progress:
    """Progress lines on a stream: done / total, failures, elapsed time and the estimated time left (from the
    mean time per task computed in this run). At most one line per ``interval`` seconds, and the last."""

    def __init__(self, name: str, total: int, skipped: int, stream=None, interval: float = 1.0):
        self.name, self.total, self.skipped = name, total, skipped
        self.todo = total - skipped
        self.stream = stream if stream is not None else sys.stderr
        self.interval = interval
        self.t0 = time.perf_counter()
        self.last = -math.inf
        self.finished = 0
        self.failed = 0

    def line(self) -> str:
        el = time.perf_counter() - self.t0
        left = self.todo - self.finished
        eta = el / self.finished * left if self.finished else math.inf
        s = (f"{self.name}: {self.skipped + self.finished}/{self.total} tasks done ({self.skipped} earlier, "
             f"{self.finished} now")
        if self.failed:
            s += f", {self.failed} failed"
        s += f"), {_duration(el)} elapsed"
        if left:
            s += f", ETA {_duration(eta)}"
        return s

    def update(self, ok: bool = True, force: bool = False) -> None:
        self.finished += 1
        self.failed += 0 if ok else 1
        now = time.perf_counter()
        if force or self.finished == self.todo or now - self.last >= self.interval:
            self.last = now
            print(self.line(), file=self.stream, flush=True)


def _execute(fn: Callable, params: dict, output: str):
    """Runs one task where it is scheduled; a task whose output appeared meanwhile (another run) is not redone."""
    out = Path(output)
    if out.exists():
        return False
    fn(params, out)
    if not out.exists():
        raise RuntimeError(f"the task wrote no output {out}")
    return True


def run_tasks(tasks: Iterable[Task], fn: Callable[[dict, Path], None], *, client=None, name: str = "tasks",
              retries: int = 2, stream=None, interval: float = 1.0) -> RunStats:
    """Runs ``fn(task.params, task.output)`` for every task whose output does not exist yet.

    client: a ``distributed.Client`` (the tasks are submitted to its cluster, each retried up to ``retries`` times
    when it raises; a task whose worker dies is rescheduled by the scheduler); None runs them here, one after the
    other, with the same retries. ``fn`` must be importable by the workers (a module-level function).
    Returns the RunStats; failures are reported on ``stream`` (stderr) and in ``failed``, not raised."""
    if retries < 0:
        raise ValueError(f"retries must be >= 0 (got {retries})")
    tasks = list(tasks)
    keys = [t.key for t in tasks]
    if len(set(keys)) != len(keys):
        raise ValueError("two tasks have the same parameters (the grid has a repeated value)")
    stream = stream if stream is not None else sys.stderr
    t0 = time.perf_counter()
    todo = [t for t in tasks if not t.done()]
    stats = RunStats(total=len(tasks), skipped=len(tasks) - len(todo))
    progress = Progress(name, len(tasks), stats.skipped, stream=stream, interval=interval)
    print(f"{name}: {len(tasks)} tasks, {stats.skipped} finished earlier, {len(todo)} to run"
          + (f" on {_client_desc(client)}" if client is not None and todo else ""), file=stream, flush=True)
    if client is None:
        for t in todo:
            for attempt in range(retries + 1):
                try:
                    _execute(fn, t.params, str(t.output))
                    stats.computed += 1
                    progress.update(True)
                    break
                except Exception as e:  # noqa: BLE001 - a task's failure is reported, the others go on
                    if attempt == retries:
                        stats.failed[t.key] = f"{type(e).__name__}: {e}"
                        print(f"{name}: task {t.key} {t.params} failed: {traceback.format_exc().strip()}",
                              file=stream, flush=True)
                        progress.update(False)
    elif todo:
        from distributed import as_completed  # noqa: PLC0415
        futures = {}
        for t in todo:
            f = client.submit(_execute, fn, t.params, str(t.output), key=f"{t.key}-{os.getpid()}-{id(t):x}",
                              retries=retries, pure=False)
            futures[f] = t
        for f in as_completed(list(futures)):
            t = futures[f]
            if f.status == "finished":
                # False: the output was found written when the task started (by an earlier attempt whose worker
                # was lost after it finished, or by another run): computed all the same
                stats.computed += 1
                progress.update(True)
            else:
                try:
                    exc = f.exception()
                    msg = f"{type(exc).__name__}: {exc}"
                except Exception as e:  # noqa: BLE001 - e.g. a cancelled future
                    msg = f"{type(e).__name__}: {e}"
                stats.failed[t.key] = msg
                print(f"{name}: task {t.key} {t.params} failed: {msg}", file=stream, flush=True)
                progress.update(False)
            f.release()
    stats.seconds = time.perf_counter() - t0
    return stats


def _client_desc(client) -> str:
    try:
        n = len(client.scheduler_info().get("workers", {}))
        return f"{n} Dask worker(s) at {client.scheduler.address}"
    except Exception:  # noqa: BLE001 - only a description
        return "a Dask cluster"
