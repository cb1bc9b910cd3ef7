"""The lock of an output folder: one run at a time writes into it.

The lock is the file ``DIR/.cvomni.lock``, created with ``O_CREAT | O_EXCL`` (atomic on local file systems and on
NFS v3 and later), holding one line::

    pid=<pid> host=<hostname> tool=<name> started=<ISO 8601 UTC time>

(the format the C++ tools write too). A second run into the same folder is refused with a message naming the
holder. A lock whose pid is no longer alive on this host is stale (its run was killed) and is taken over; a lock
held on another host is never taken over, as its process cannot be checked from here. The lock is removed when
the run ends (``release`` or leaving the ``with`` block), and only if it is still the one this run wrote.

Example::

    with FolderLock(out, tool="sweep"):
        ...  # write into out
"""

from __future__ import annotations

import errno
import os
import socket
import time
from pathlib import Path
from typing import Optional

__all__ = ["FolderLock", "FolderLockedError", "LOCK_NAME", "parse_lock_line"]

LOCK_NAME = ".cvomni.lock"


class FolderLockedError(RuntimeError):
    """The folder is locked by a live run (or by a run on another host)."""


def parse_lock_line(text: str) -> dict:
    """The fields of a lock line as a dict ("pid", "host", "tool", "started"; missing ones absent)."""
    fields = {}
    for item in text.strip().split():
        key, sep, value = item.partition("=")
        if sep:
            fields[key] = value
    return fields


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, owned by another user
        return True
    return True


class FolderLock:
    """Lock of the folder ``folder`` (created if missing) for the tool named ``tool``."""

    def __init__(self, folder: str | os.PathLike, tool: str):
        if not tool or any(c.isspace() for c in tool):
            raise ValueError(f"tool must be a non-empty name without spaces (got {tool!r})")
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self.tool = tool
        self._line: Optional[str] = None

    @property
    def held(self) -> bool:
        return self._line is not None

    def _make_line(self) -> str:
        started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        return f"pid={os.getpid()} host={socket.gethostname()} tool={self.tool} started={started}\n"

    def _try_create(self) -> bool:
        line = self._make_line()
        try:
            fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            return False
        try:
            os.write(fd, line.encode())
            os.fsync(fd)
        finally:
            os.close(fd)
        self._line = line
        return True

    def _read(self) -> Optional[str]:
        try:
            return self.path.read_text(encoding="utf-8", errors="replace")
        except FileNotFoundError:
            return None

    def _is_stale(self, text: str) -> bool:
        f = parse_lock_line(text)
        if f.get("host") != socket.gethostname():
            return False
        try:
            pid = int(f.get("pid", ""))
        except ValueError:
            return False  # not a lock line we understand: leave it to the user
        return not _pid_alive(pid)

    def _take_over(self, text: str) -> None:
        """Moves the stale lock aside; puts it back if it changed meanwhile (another run took it over first)."""
        aside = self.path.with_name(f"{LOCK_NAME}.stale.{os.getpid()}")
        try:
            os.replace(self.path, aside)
        except FileNotFoundError:
            return
        try:
            moved = aside.read_text(encoding="utf-8", errors="replace")
        except FileNotFoundError:
            return
        if moved != text:  # a live lock written after we read the stale one: restore it unless one exists again
            try:
                os.link(aside, self.path)
            except OSError as e:
                if e.errno != errno.EEXIST:
                    raise
        try:
            aside.unlink()
        except FileNotFoundError:
            pass

    def acquire(self) -> "FolderLock":
        """Takes the lock; raises FolderLockedError naming the holder when a live run has it."""
        if self.held:
            return self
        self.folder.mkdir(parents=True, exist_ok=True)
        for _ in range(5):
            if self._try_create():
                return self
            text = self._read()
            if text is None:
                continue  # released meanwhile
            if not self._is_stale(text):
                f = parse_lock_line(text)
                holder = text.strip() or "(an empty lock file)"
                where = ("" if f.get("host") == socket.gethostname() else
                         "; it was taken on another host, so it is never treated as stale: delete the file if "
                         "that run is over")
                raise FolderLockedError(f"{self.folder} is in use by another run: {self.path} holds "
                                        f"'{holder}'{where}")
            self._take_over(text)
        raise FolderLockedError(f"could not take the lock {self.path} (it keeps changing)")

    def release(self) -> None:
        """Removes the lock file if it is still the one this object wrote."""
        if self._line is None:
            return
        if self._read() == self._line:
            try:
                self.path.unlink()
            except FileNotFoundError:
                pass
        self._line = None

    def __enter__(self) -> "FolderLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
