"""python -m cvomni.sweep and the task machinery it runs on (cvomni.tasks, cvomni.cluster, cvomni.folder_lock):
the same numbers from a LocalCluster of 2 workers as from a serial run, the numbers of the benchmark's own trial
functions, a resumed run that recomputes nothing finished, tasks whose worker is killed or that raise once being
retried, atomic outputs, the output-folder lock, the Slurm job script and bad flags."""

import csv
import math
import os
import stat
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cvomni
from cvomni import sweep, tasks
from cvomni.bench import common as C
from cvomni.bench import noise as N
from cvomni.folder_lock import LOCK_NAME, FolderLock, FolderLockedError, parse_lock_line

distributed = pytest.importorskip("distributed")

# Two settings of each kind, one trial: 4 tasks of 0.1-0.7 s.
TINY = ["--kinds", "two-view,sequence", "--b-r2", "-0.1", "--fov", "183", "--rotation", "10", "--step", "10",
        "--noise", "0.5,1", "--outliers", "0.3", "--trials", "1", "--pairs", "2", "--frames", "4"]
NUMBERS = ("ray", "rot", "tdir", "precision", "recall")


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def numbers(rows):
    """The results without the run times: what must not depend on where the tasks ran."""
    return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    assert sweep.main(TINY + ["--serial", "--out", str(out)]) == 0
    return out


def test_local_cluster_of_two_workers_gives_the_serial_numbers(serial_run, tmp_path):
    out = tmp_path / "dask"
    assert sweep.main(TINY + ["--workers", "2", "--out", str(out)]) == 0
    a, b = read_csv(serial_run / "results.csv"), read_csv(out / "results.csv")
    assert len(a) == 2 * len(N.TWO_VIEW_METHODS) + 2 * len(N.METHODS)
    assert numbers(a) == numbers(b)
    # Not vacuous: finite errors that differ between the settings.
    rays = [float(r["ray"]) for r in a if r["method"] == "refined" and r["kind"] == "two-view"]
    assert all(math.isfinite(x) for x in rays) and len(set(rays)) == len(rays)
    assert not (out / LOCK_NAME).exists() and not (serial_run / LOCK_NAME).exists()
    assert (out / "summary.csv").is_file() and (out / "sweep_two-view.png").stat().st_size > 1000


def test_task_values_are_those_of_the_benchmark_trials(serial_run):
    # The two-view task at 1 px, computed again from the benchmark's function and seed rule.
    rows = read_csv(serial_run / "results.csv")
    cam = N.true_camera(fov=183.0, radius=480.0, b_r2=-0.1)
    seed = N.trial_seed(0, 1.0, 0.3, 0) + 10 * 17
    res, _ = N.run_two_view_trial(cam, 10.0, 1.0, 0.3, seed, 2, max(1.0, 3.0))
    for m in N.TWO_VIEW_METHODS:
        row = next(r for r in rows if r["kind"] == "two-view" and r["trial"] == "0" and r["noise"] == "1.0"
                   and r["method"] == m)
        assert int(row["seed"]) == seed
        for q in NUMBERS:
            want = C.nanmedian([e[q] for e in res[m]])
            got = float(row[q]) if row[q] != "" else float("nan")
            assert (math.isnan(want) and math.isnan(got)) or got == want, (m, q)
    # summary.csv: the median over the trials (one here), and the median of several rows
    summ = read_csv(serial_run / "summary.csv")
    s = next(r for r in summ if r["kind"] == "sequence" and r["noise"] == "0.5" and r["method"] == "many-view")
    v = [float(r["ray"]) for r in rows if r["kind"] == "sequence" and r["noise"] == "0.5"
         and r["method"] == "many-view"]
    assert int(s["trials"]) == 1 and float(s["ray"]) == v[0]
    fake = [dict(rows[0], trial=k, ray=x) for k, x in enumerate((3.0, 1.0, float("nan"), 2.0))]
    assert sweep.summarize(fake)[0]["ray"] == 2.0 and sweep.summarize(fake)[0]["trials"] == 4


def count_calls(monkeypatch):
    calls = []
    for name in ("run_two_view_trial", "run_trial"):
        orig = getattr(N, name)

        def wrapped(*a, _orig=orig, _name=name, **k):
            calls.append(_name)
            return _orig(*a, **k)
        monkeypatch.setattr(N, name, wrapped)
    return calls


def test_a_resumed_run_recomputes_nothing_that_was_finished(serial_run, tmp_path, monkeypatch, capsys):
    out = tmp_path / "resume"
    files = sorted((serial_run / "tasks").glob("*.json"))
    assert len(files) == 4
    (out / "tasks").mkdir(parents=True)
    for f in files[:2]:  # a run killed after two tasks
        (out / "tasks" / f.name).write_bytes(f.read_bytes())
    before = {f.name: (f.stat().st_ino, f.stat().st_mtime_ns) for f in (out / "tasks").glob("*.json")}
    calls = count_calls(monkeypatch)
    assert sweep.main(TINY + ["--serial", "--out", str(out)]) == 0
    assert len(calls) == 2
    assert {f.name: (f.stat().st_ino, f.stat().st_mtime_ns) for f in (out / "tasks").glob("*.json")
            if f.name in before} == before
    assert numbers(read_csv(out / "results.csv")) == numbers(read_csv(serial_run / "results.csv"))
    calls.clear()
    assert sweep.main(TINY + ["--serial", "--out", str(out)]) == 0
    assert calls == []
    assert "0 task(s) computed, 4 finished earlier" in capsys.readouterr().err


def test_a_run_interrupted_mid_way_resumes(tmp_path, monkeypatch):
    out = tmp_path / "interrupted"
    calls = count_calls(monkeypatch)
    orig = N.run_two_view_trial

    def dies_on_the_third(*a, **k):
        if len(calls) == 2:
            raise KeyboardInterrupt  # the run is stopped while a task runs
        return orig(*a, **k)
    monkeypatch.setattr(N, "run_two_view_trial", dies_on_the_third)
    args = TINY + ["--kinds", "two-view", "--trials", "2", "--serial", "--out", str(out)]
    with pytest.raises(KeyboardInterrupt):
        sweep.main(args)
    assert len(list((out / "tasks").glob("*.json"))) == 2
    assert not [p for p in (out / "tasks").iterdir() if p.name.startswith(".")]  # no partial output
    assert not (out / LOCK_NAME).exists()
    monkeypatch.setattr(N, "run_two_view_trial", orig)
    calls = count_calls(monkeypatch)
    assert sweep.main(args) == 0
    assert len(calls) == 2 and len(read_csv(out / "results.csv")) == 4 * len(N.TWO_VIEW_METHODS)


# --- the task machinery on a LocalCluster of 2 workers -------------------------------------------------------------

def write_square(params, output):
    """A task: params["x"] squared, written atomically, and a line appended to the execution log."""
    with open(params["log"], "a") as f:
        f.write(f"{params['x']}\n")
    tasks.atomic_write_text(output, f"{params['x'] ** 2}\n")


def kill_worker_once(params, output):
    """A task that kills its worker process the first time (the marker file does not exist yet)."""
    marker = Path(params["marker"])
    if params["x"] == 2 and not marker.exists():
        marker.write_text("killed\n")
        os._exit(1)
    write_square(params, output)


def raise_once(params, output):
    marker = Path(params["marker"])
    if params["x"] == 1 and not marker.exists():
        marker.write_text("raised\n")
        raise RuntimeError("a transient failure")
    write_square(params, output)


def always_raise(params, output):
    if params["x"] == 3:
        raise ValueError("a broken setting")
    write_square(params, output)


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                       silence_logs=50)
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def square_tasks(folder, n=5, **extra):
    folder.mkdir(parents=True, exist_ok=True)
    log = folder / "log.txt"
    ts = [tasks.Task("sq", dict(x=x, log=str(log), **extra), "v1", folder / "out" / f"{x}.txt") for x in range(n)]
    return ts, log


def test_a_task_whose_worker_is_killed_is_retried(client, tmp_path):
    ts, log = square_tasks(tmp_path, marker=str(tmp_path / "marker"))
    stats = tasks.run_tasks(ts, kill_worker_once, client=client, name="test")
    assert (tmp_path / "marker").exists(), "the worker was not killed: the test would pass vacuously"
    assert stats.failed == {} and stats.computed == 5
    assert [int(t.output.read_text()) for t in ts] == [x * x for x in range(5)]
    assert sorted(int(x) for x in log.read_text().split()) == list(range(5))


def test_a_task_that_raises_once_is_retried_and_a_broken_one_reported(client, tmp_path):
    ts, log = square_tasks(tmp_path, marker=str(tmp_path / "marker"))
    stats = tasks.run_tasks(ts, raise_once, client=client, name="test", retries=1)
    assert (tmp_path / "marker").exists() and stats.failed == {} and stats.computed == 5
    # serial runs retry the same way
    ts2, _ = square_tasks(tmp_path / "serial", marker=str(tmp_path / "marker_serial"))
    assert tasks.run_tasks(ts2, raise_once, name="test", retries=1).computed == 5
    # a task failing every time: reported, the others finish
    ts3, _ = square_tasks(tmp_path / "broken")
    stats = tasks.run_tasks(ts3, always_raise, client=client, name="test", retries=1)
    assert list(stats.failed) == [ts3[3].key] and "a broken setting" in stats.failed[ts3[3].key]
    assert stats.computed == 4 and not ts3[3].output.exists()


def test_the_sweep_runs_on_a_scheduler_address(client, serial_run, tmp_path):
    out = tmp_path / "remote"
    assert sweep.main(TINY + ["--kinds", "two-view", "--scheduler", client.scheduler.address, "--out", str(out)]) == 0
    want = [r for r in numbers(read_csv(serial_run / "results.csv")) if r["kind"] == "two-view"]
    assert numbers(read_csv(out / "results.csv")) == want and len(want) == 2 * len(N.TWO_VIEW_METHODS)


def test_task_names_hash_the_parameters_and_the_version():
    a = tasks.task_key("k", {"x": 1, "y": 2.0}, "v1")
    assert a == tasks.task_key("k", {"y": 2.0, "x": 1}, "v1")
    assert a.startswith("k-") and len(a) == 2 + 16
    assert a != tasks.task_key("k", {"x": 1, "y": 2.5}, "v1") and a != tasks.task_key("k", {"x": 1, "y": 2.0}, "v2")
    with pytest.raises(ValueError, match="same parameters"):
        tasks.run_tasks([tasks.Task("k", {"x": 1}, "v", Path("a")), tasks.Task("k", {"x": 1}, "v", Path("b"))],
                        write_square)


# --- atomic outputs ------------------------------------------------------------------------------------------------

def test_atomic_write_leaves_the_old_file_or_the_new_one(tmp_path, monkeypatch):
    p = tmp_path / "r.json"
    tasks.atomic_write_text(p, "old\n")

    def fail(*_):
        raise OSError("disk full")
    monkeypatch.setattr(tasks.os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        tasks.atomic_write_text(p, "new\n")
    monkeypatch.undo()
    assert p.read_text() == "old\n" and sorted(x.name for x in tmp_path.iterdir()) == ["r.json"]
    tasks.atomic_write_text(p, "new\n")
    assert p.read_text() == "new\n" and sorted(x.name for x in tmp_path.iterdir()) == ["r.json"]


def test_atomic_write_replaces_only_a_regular_file(tmp_path):
    # a FIFO, a folder, a link to a FIFO and a dangling link stay what they are; a link to a regular file is followed
    # by the check (the file it names is regular) and replaced by the new file, as os.replace does
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    (tmp_path / "folder").mkdir()
    (tmp_path / "to_fifo").symlink_to(fifo)
    (tmp_path / "dangling").symlink_to(tmp_path / "nothing")
    for name, kind in (("fifo", "a FIFO"), ("folder", "a folder"), ("to_fifo", "a FIFO"),
                       ("dangling", "a symbolic link to nothing")):
        with pytest.raises(ValueError, match=f"'{tmp_path / name}' (exists and )?is {kind}"):
            tasks.atomic_write_text(tmp_path / name, "x\n")
    assert fifo.is_fifo() and (tmp_path / "folder").is_dir() and (tmp_path / "to_fifo").is_symlink()
    assert sorted(x.name for x in tmp_path.iterdir()) == ["dangling", "fifo", "folder", "to_fifo"]  # no temporaries
    if os.geteuid() == 0:  # a character device (as root only): /dev/null's numbers
        dev = tmp_path / "null"
        os.mknod(dev, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        with pytest.raises(ValueError, match="is a character device"):
            tasks.atomic_write_text(dev, "x\n")
        assert stat.S_ISCHR(os.lstat(dev).st_mode)


def test_atomic_folder_appears_complete_or_not_at_all(tmp_path):
    dest = tmp_path / "seq"
    with pytest.raises(RuntimeError):
        with tasks.atomic_folder(dest) as tmp:
            (tmp / "a.txt").write_text("half")
            raise RuntimeError("killed")
    assert list(tmp_path.iterdir()) == []
    with tasks.atomic_folder(dest) as tmp:
        (tmp / "a.txt").write_text("whole")
        assert not dest.exists()
    assert (dest / "a.txt").read_text() == "whole" and [p.name for p in tmp_path.iterdir()] == ["seq"]


# --- the folder lock -----------------------------------------------------------------------------------------------

def dead_pid():
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_the_lock_refuses_a_second_run_and_names_the_holder(tmp_path):
    with FolderLock(tmp_path, "sweep") as lock:
        line = (tmp_path / LOCK_NAME).read_text()
        assert line.endswith("\n") and line.count("\n") == 1
        f = parse_lock_line(line)
        assert f["pid"] == str(os.getpid()) and f["host"] == socket.gethostname() and f["tool"] == "sweep"
        assert f["started"].endswith("Z") and len(f["started"]) == len("2026-01-01T00:00:00Z")
        with pytest.raises(FolderLockedError, match=f"pid={os.getpid()} host=.* tool=sweep"):
            FolderLock(tmp_path, "dataset").acquire()
        assert lock.held
    assert not (tmp_path / LOCK_NAME).exists()


def test_a_stale_lock_is_taken_over_and_a_foreign_host_one_is_not(tmp_path):
    pid = dead_pid()
    (tmp_path / LOCK_NAME).write_text(f"pid={pid} host={socket.gethostname()} tool=omni_render "
                                      "started=2026-01-01T00:00:00Z\n")
    with FolderLock(tmp_path, "sweep"):
        assert parse_lock_line((tmp_path / LOCK_NAME).read_text())["pid"] == str(os.getpid())
    assert list(tmp_path.iterdir()) == []
    # a live pid on this host (our parent) and any pid on another host are respected
    for host, p in ((socket.gethostname(), os.getppid()), ("another-host.example", pid)):
        (tmp_path / LOCK_NAME).write_text(f"pid={p} host={host} tool=omni_calibrate started=2026-01-01T00:00:00Z\n")
        with pytest.raises(FolderLockedError, match=f"pid={p} host={host}"):
            FolderLock(tmp_path, "sweep").acquire()
        assert (tmp_path / LOCK_NAME).exists()


def test_the_cli_refuses_a_locked_folder(tmp_path, capsys):
    with FolderLock(tmp_path, "dataset"):
        assert sweep.main(TINY + ["--serial", "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        assert "in use by another run" in err and "tool=dataset" in err and f"pid={os.getpid()}" in err
    assert not (tmp_path / "results.csv").exists()


# --- Slurm and bad flags -------------------------------------------------------------------------------------------

def test_the_slurm_cluster_gets_the_job_script_of_the_flags():
    pytest.importorskip("dask_jobqueue")
    from cvomni.cluster import slurm_cluster
    _, args = sweep.parse_args(["--quick", "--slurm", "--slurm-queue", "short", "--slurm-account", "proj42",
                                "--slurm-cores", "8", "--slurm-memory", "16GB", "--slurm-walltime", "02:30:00",
                                "--slurm-jobs", "3", "--slurm-setup", "source /opt/venv/bin/activate"])
    cluster = slurm_cluster(args, "cvomni-sweep")
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    for want in ("#SBATCH -J cvomni-sweep", "#SBATCH -p short", "#SBATCH -A proj42", "#SBATCH -n 1",
                 "#SBATCH --cpus-per-task=8", "#SBATCH --mem=15G", "#SBATCH -t 02:30:00",
                 "source /opt/venv/bin/activate", sys.executable, "--nworkers 8", "--nthreads 1"):
        assert want in script, (want, script)
    assert script.index("source /opt/venv/bin/activate") < script.index(sys.executable)


@pytest.mark.parametrize("argv, flag", [
    (["--workers", "-1"], "--workers"),
    (["--serial", "--workers", "2"], "--serial"),
    (["--scheduler", "tcp://h:8786", "--slurm"], "--scheduler"),
    (["--scheduler", "tcp://h:8786", "--workers", "2"], "--workers"),
    (["--slurm-queue", "short"], "--slurm-queue"),
    (["--slurm", "--slurm-walltime", "2h"], "--slurm-walltime"),
    (["--slurm", "--slurm-memory", "lots"], "--slurm-memory"),
    (["--slurm", "--slurm-cores", "0"], "--slurm-cores"),
    (["--retries", "-1"], "--retries"),
    (["--noise", "1,abc"], "--noise"),
    (["--noise", "1,1"], "--noise"),
    (["--outliers", "0.95"], "--outliers"),
    (["--rotation", "0"], "--rotation"),
    (["--fov", "400"], "--fov"),
    (["--trials", "0"], "--trials"),
    (["--frames", "2"], "--frames"),
    (["--pairs", "0"], "--pairs"),
    (["--kinds", "three-view"], "--kinds"),
])
def test_bad_flags_are_refused_naming_the_flag(argv, flag, capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        sweep.main(["--quick", "--out", str(tmp_path / "o")] + argv)
    assert e.value.code == 2
    assert flag in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_package_imports_without_dask():
    code = ("import sys; sys.modules['distributed'] = None; sys.modules['dask'] = None; sys.modules['dask_jobqueue']"
            " = None\nimport cvomni, cvomni.sweep, cvomni.dataset, cvomni.tasks, cvomni.cluster\n"
            "from cvomni.cluster import open_client\nimport argparse\n"
            "a = argparse.Namespace(serial=False, workers=2, scheduler=None, slurm=False)\n"
            "try:\n    open_client(a).__enter__()\nexcept ImportError as e:\n    print('ERR', e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ.copy())
    assert r.returncode == 0, r.stderr
    assert "ERR" in r.stdout and "dask[distributed]" in r.stdout


def test_the_sequence_step_is_the_angle_between_consecutive_centres():
    cam = N.true_camera()
    for step in (10.0, 25.0):
        poses, pairs = N.make_sequence(cam, 3, 0.0, 0.0, 1, step_deg=step)
        c = [-R.T @ t for R, t in poses]
        chord = 2 * N.CIRCLE_RADIUS * math.sin(math.radians(step) / 2)
        assert np.linalg.norm(c[1] - c[0]) == pytest.approx(chord, rel=1e-12)
        assert np.linalg.norm(c[2] - c[1]) == pytest.approx(chord, rel=1e-12) and len(pairs) == 2
