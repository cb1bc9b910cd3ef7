"""Where the tasks of ``python -m cvomni.sweep`` and ``python -m cvomni.dataset`` run: this process (``--serial``
or ``--workers 0``), a Dask LocalCluster of ``--workers N`` processes with one thread each (the default, N = the
number of CPUs), an existing Dask cluster (``--scheduler ADDRESS``, or the path of a scheduler file), or Slurm
through dask-jobqueue (``--slurm`` with ``--slurm-queue``, ``--slurm-cores``, ``--slurm-memory``,
``--slurm-walltime``, ``--slurm-jobs``, ...). See docs/cluster.md.

Dask (``dask[distributed]``) and dask-jobqueue are needed only for the modes that use them; a missing one is named
in the error."""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import sys
from pathlib import Path

__all__ = ["add_cluster_arguments", "check_cluster_arguments", "open_client", "slurm_cluster", "require"]

_WALLTIME = re.compile(r"^(\d+-)?\d{1,3}:\d{2}(:\d{2})?$|^\d+$")


def require(module: str, pip_name: str, what: str):
    """Imports ``module`` or raises ImportError saying which pip package gives it and what needs it."""
    import importlib  # noqa: PLC0415
    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(f"{what} needs {pip_name} (pip install '{pip_name}'); {e}") from e


def add_cluster_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("where the tasks run")
    g.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local Dask cluster, one thread each (default: the number of "
                        "CPUs); 0 runs every task in this process, one after the other")
    g.add_argument("--serial", action="store_true", help="run every task in this process (as --workers 0)")
    g.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler (tcp://host:8786) or its scheduler file (JSON), instead of "
                        "a local cluster")
    g.add_argument("--retries", type=int, default=2, metavar="N",
                   help="times a task that raised is run again (default 2); a task whose worker died is "
                        "rescheduled by Dask")
    s = p.add_argument_group("Slurm (through dask-jobqueue; see docs/cluster.md)")
    s.add_argument("--slurm", action="store_true", help="run the workers as Slurm jobs")
    s.add_argument("--slurm-queue", metavar="PARTITION", help="the partition (sbatch -p)")
    s.add_argument("--slurm-account", metavar="ACCOUNT", help="the account to charge (sbatch -A)")
    s.add_argument("--slurm-cores", type=int, default=4, metavar="N",
                   help="cores per job, one single-threaded worker process on each (default 4)")
    s.add_argument("--slurm-memory", default="8GB", metavar="SIZE", help="memory per job (default 8GB)")
    s.add_argument("--slurm-walltime", default="01:00:00", metavar="TIME",
                   help="time limit per job, [D-]HH:MM[:SS] (default 01:00:00)")
    s.add_argument("--slurm-jobs", type=int, default=2, metavar="N", help="jobs to submit (default 2)")
    s.add_argument("--slurm-interface", metavar="NAME",
                   help="network interface the workers and the scheduler talk over, e.g. ib0 (default: the "
                        "host's address)")
    s.add_argument("--slurm-setup", action="append", default=[], metavar="COMMAND",
                   help="a shell line run in each job before the worker starts, e.g. 'source venv/bin/activate' "
                        "(repeatable)")


def check_cluster_arguments(p: argparse.ArgumentParser, args) -> None:
    """p.error (exit 2, naming the flag) for a bad or contradictory value."""
    if args.workers is not None and args.workers < 0:
        p.error(f"--workers must be >= 0 (got {args.workers})")
    if args.retries < 0:
        p.error(f"--retries must be >= 0 (got {args.retries})")
    if args.serial and args.workers not in (None, 0):
        p.error("--serial and --workers N > 0 contradict each other")
    modes = [name for name, on in (("--serial/--workers 0", args.serial or args.workers == 0),
                                   ("--scheduler", args.scheduler is not None), ("--slurm", args.slurm)) if on]
    if len(modes) > 1:
        p.error(f"{' and '.join(modes)} cannot be combined: give one place for the tasks to run")
    if (args.scheduler is not None or args.slurm) and args.workers is not None:
        p.error("--workers sets the size of the local cluster; with --scheduler or --slurm leave it out "
                "(--slurm-jobs and --slurm-cores size a Slurm cluster)")
    if args.scheduler is not None and not args.scheduler.strip():
        p.error("--scheduler must be an address (tcp://host:8786) or a scheduler file")
    slurm_flags = {"--slurm-queue": args.slurm_queue, "--slurm-account": args.slurm_account,
                   "--slurm-interface": args.slurm_interface}
    if not args.slurm:
        given = [f for f, v in slurm_flags.items() if v is not None] + (["--slurm-setup"] if args.slurm_setup
                                                                         else [])
        if given:
            p.error(f"{', '.join(given)} need(s) --slurm")
    if args.slurm_cores < 1:
        p.error(f"--slurm-cores must be >= 1 (got {args.slurm_cores})")
    if args.slurm_jobs < 1:
        p.error(f"--slurm-jobs must be >= 1 (got {args.slurm_jobs})")
    if not _WALLTIME.match(args.slurm_walltime or ""):
        p.error(f"--slurm-walltime must be [D-]HH:MM[:SS] or minutes (got {args.slurm_walltime!r})")
    if not re.match(r"^\s*\d+(\.\d+)?\s*([kKmMgGtT]i?[bB]?|[bB])?\s*$", args.slurm_memory or ""):
        p.error(f"--slurm-memory must be a size such as 4GB or 500MB (got {args.slurm_memory!r})")


def is_serial(args) -> bool:
    return bool(args.serial or args.workers == 0)


def slurm_cluster(args, name: str = "cvomni"):
    """The dask_jobqueue.SLURMCluster of the --slurm-* flags (not scaled: no job submitted yet). Each job runs
    --slurm-cores worker processes of one thread, with the memory split between them, started by this process's
    Python executable (a path the compute nodes must see: a shared virtual environment)."""
    jq = require("dask_jobqueue", "dask-jobqueue", "--slurm")
    kw = dict(queue=args.slurm_queue, account=args.slurm_account, cores=args.slurm_cores,
              processes=args.slurm_cores, memory=args.slurm_memory, walltime=args.slurm_walltime,
              job_name=name, python=sys.executable,
              job_script_prologue=list(args.slurm_setup),
              interface=args.slurm_interface,
              scheduler_options=dict({"dashboard_address": ":0"},
                                     **({"interface": args.slurm_interface} if args.slurm_interface else {})))
    kw = {k: v for k, v in kw.items() if v is not None}
    return jq.SLURMCluster(**kw)


@contextlib.contextmanager
def open_client(args, name: str = "cvomni", stream=None):
    """Yields a distributed.Client for the flags, or None for a serial run; closes what it opened."""
    stream = stream if stream is not None else sys.stderr
    if is_serial(args):
        yield None
        return
    require("distributed", "dask[distributed]", "a Dask run (--workers N, --scheduler, --slurm)")
    from distributed import Client, LocalCluster  # noqa: PLC0415
    if args.scheduler is not None:
        target = args.scheduler
        if Path(target).is_file():
            client = Client(scheduler_file=target)
        else:
            client = Client(target, timeout="30s")
        try:
            yield client
        finally:
            client.close()
        return
    if args.slurm:
        cluster = slurm_cluster(args, name)
        cluster.scale(jobs=args.slurm_jobs)
        print(f"{name}: Slurm cluster at {cluster.scheduler_address}, {args.slurm_jobs} job(s) of "
              f"{args.slurm_cores} worker(s) requested", file=stream, flush=True)
    else:
        import dask  # noqa: PLC0415
        n = args.workers if args.workers is not None else (os.cpu_count() or 1)
        # The workers inherit this environment and configuration; each runs one task at a time on one thread,
        # without the statistical profiler (a stack sample every 10 ms: CPU time the tasks do not need).
        with dask.config.set({"distributed.worker.profile.enabled": False}):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                                   silence_logs=40)
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()
