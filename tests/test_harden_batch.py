"""``livesketch batch`` hardened: nothing outside OUT is read, written or deleted through a link in
it; every input is a regular file read with a cap; a Ray address where nothing listens fails fast.

The optimisation itself is replaced by a stand-in that writes an ``animation.svg`` (the file
handling around it is what is tested; test_batch.py and test_ray.py run real jobs).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from livesketch.batch import JobsFileError, execute, load_jobs, run_batch
from livesketch.batch.jobs import path_digest
from livesketch.cli import main
from livesketch.errors import LiveSketchError

EXAMPLES = Path(__file__).resolve().parents[1] / "livesketch" / "examples"
LINE = {"sketch": str(EXAMPLES / "fish.svg"), "prompt": "A fish.", "prior": "toy", "steps": 2}
#: runs the CLI with at most 1 GiB of address space: a read without a cap fails here, not the machine
CAPPED_CLI = (
    "import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30)); "
    "from livesketch.cli import main; sys.exit(main(sys.argv[1:]))"
)


@pytest.fixture
def fake_optimise(monkeypatch):
    """The job's optimisation replaced by writing ``animation.svg`` into its folder, as animate would."""

    def optimise(job, folder: Path) -> None:
        (folder / "animation.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg"/>\n', encoding="utf-8")

    monkeypatch.setattr(execute, "_optimise", optimise)


def write_jobs(path: Path, lines: list) -> Path:
    path.write_text("".join((x if isinstance(x, str) else json.dumps(x)) + "\n" for x in lines), encoding="utf-8")
    return path


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file below ``folder`` (outside OUT) and its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def outside(tmp_path: Path) -> Path:
    """A folder beside OUT holding a precious file."""
    folder = tmp_path / "elsewhere"
    (folder / "0").mkdir(parents=True)
    (folder / "precious.txt").write_text("keep me", encoding="utf-8")
    (folder / "0" / "precious.txt").write_text("keep me too", encoding="utf-8")
    return folder


def one_error_line(err: str) -> str:
    assert err.count("\n") == 1 and err.startswith("livesketch: error: ") and "Traceback" not in err, err
    return err


def test_a_linked_partial_folder_is_replaced_and_what_it_points_at_is_kept(tmp_path, fake_optimise):
    elsewhere, out = outside(tmp_path), tmp_path / "out"
    out.mkdir()
    (out / ".partial").symlink_to(elsewhere, target_is_directory=True)
    before = snapshot(elsewhere)
    (record,) = run_batch(load_jobs(write_jobs(tmp_path / "jobs.jsonl", [LINE])), out)
    assert record["status"] == "done", record
    assert snapshot(elsewhere) == before
    assert (out / ".partial").is_dir() and not (out / ".partial").is_symlink()
    assert (out / "0" / "animation.svg").is_file() and not (out / "0").is_symlink()


def test_a_linked_or_link_holding_partial_job_folder_is_never_followed(tmp_path, fake_optimise):
    elsewhere, out = outside(tmp_path), tmp_path / "out"
    jobs = load_jobs(write_jobs(tmp_path / "jobs.jsonl", [LINE, LINE]))
    # job 0: its partial folder is a link to a folder that even carries the job's fingerprint
    (elsewhere / "0" / execute.FINGERPRINT).write_text(jobs[0].fingerprint(), encoding="utf-8")
    (out / ".partial").mkdir(parents=True)
    (out / ".partial" / "0").symlink_to(elsewhere / "0", target_is_directory=True)
    # job 1: a real partial folder of its fingerprint, but its animation.svg links outside
    (out / ".partial" / "1").mkdir()
    (out / ".partial" / "1" / execute.FINGERPRINT).write_text(jobs[1].fingerprint(), encoding="utf-8")
    (out / ".partial" / "1" / "animation.svg").symlink_to(elsewhere / "precious.txt")
    before = snapshot(elsewhere)
    records = run_batch(jobs, out)
    assert [r["status"] for r in records] == ["done", "done"], records
    assert snapshot(elsewhere) == before
    for i in (0, 1):
        assert not (out / str(i)).is_symlink() and not (out / str(i) / "animation.svg").is_symlink()
        assert (out / str(i) / "animation.svg").read_text().startswith("<svg")


def test_linked_reports_and_temporary_files_are_replaced_not_written_through(tmp_path, fake_optimise):
    elsewhere, out = outside(tmp_path), tmp_path / "out"
    out.mkdir()
    names = ("summary.jsonl", "summary.jsonl.tmp", "index.html", "index.html.tmp")
    for name in names:
        (out / name).symlink_to(elsewhere / "precious.txt")
    (out / "stray.tmp").symlink_to(elsewhere / "new.txt")  # dangling: writing through it would create it
    before = snapshot(elsewhere)
    (record,) = run_batch(load_jobs(write_jobs(tmp_path / "jobs.jsonl", [LINE])), out)
    assert record["status"] == "done"
    assert snapshot(elsewhere) == before
    for name in ("summary.jsonl", "index.html"):
        assert (out / name).is_file() and not (out / name).is_symlink()
    assert json.loads((out / "summary.jsonl").read_text())["job"] == 0
    assert not any((out / f"{n}.tmp").exists() for n in ("summary.jsonl", "index.html"))


def test_a_linked_job_folder_fails_that_job_and_is_never_read(tmp_path, fake_optimise):
    elsewhere, out = outside(tmp_path), tmp_path / "out"
    jobs = load_jobs(write_jobs(tmp_path / "jobs.jsonl", [LINE, {**LINE, "seed": 1}]))
    # a finished-looking folder outside, with job 0's very fingerprint: following the link would skip the job
    done = {"job": 0, "status": "done", "outputs": ["0/animation.svg"], "fingerprint": jobs[0].fingerprint()}
    (elsewhere / "0" / execute.JOB_JSON).write_text(json.dumps(done), encoding="utf-8")
    out.mkdir()
    (out / "0").symlink_to(elsewhere / "0", target_is_directory=True)
    before = snapshot(elsewhere)
    records = run_batch(jobs, out)
    assert [r["status"] for r in records] == ["failed", "done"], records
    assert "is a symbolic link, not a job folder" in records[0]["error"]
    assert snapshot(elsewhere) == before and (out / "0").is_symlink()


def fifo(tmp_path: Path) -> Path:
    path = tmp_path / "pipe.svg"
    os.mkfifo(path)
    return path


@pytest.mark.timeout(120)
@pytest.mark.parametrize("sketch", ["/dev/zero", "/", "fifo", "big"])
def test_a_sketch_that_is_not_a_small_regular_file_is_refused_before_anything_reads_it(tmp_path, capsys, sketch):
    if sketch == "fifo":
        sketch = str(fifo(tmp_path))
    elif sketch == "big":
        with open(tmp_path / "big.svg", "wb") as f:
            f.truncate(3 * 2**30)  # sparse: 3 GB that take no disk
        sketch = str(tmp_path / "big.svg")
    elif not Path(sketch).exists():
        pytest.skip(f"{sketch} does not exist here")
    jobs = write_jobs(tmp_path / "jobs.jsonl", [{**LINE, "sketch": sketch}])
    with pytest.raises(JobsFileError) as info:
        load_jobs(jobs)
    assert "line 1 (job 0): the sketch" in str(info.value)
    assert main(["batch", str(jobs), "-o", str(tmp_path / "out")]) == 2
    err = one_error_line(capsys.readouterr().err)
    assert "is not a regular file" in err or "is larger than 5.0 MB" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.timeout(120)
@pytest.mark.parametrize("kind", ["/dev/zero", "fifo", "big"])
def test_a_jobs_file_that_is_not_a_small_regular_file_is_one_line(tmp_path, kind):
    if kind == "fifo":
        jobs = fifo(tmp_path)
    elif kind == "big":
        jobs = tmp_path / "jobs.jsonl"
        with open(jobs, "wb") as f:
            f.truncate(3 * 2**30)
    else:
        jobs = Path(kind)
        if not jobs.exists():
            pytest.skip(f"{kind} does not exist here")
    run = subprocess.run(
        [sys.executable, "-c", CAPPED_CLI, "batch", str(jobs), "-o", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=90,  # a FIFO must not block the open: the safety net, far above the expected second
    )
    assert run.returncode == 2, run.stderr
    err = one_error_line(run.stderr)
    assert "the jobs file" in err and ("is not a regular file" in err or "is larger than" in err)


@pytest.mark.timeout(120)
def test_a_reference_folder_is_hashed_frame_by_frame_with_a_cap_and_regular_files_only(tmp_path):
    frames = tmp_path / "frames"
    frames.mkdir()
    (frames / "1.png").write_bytes(b"x" * 5000)
    (frames / "notes").mkdir()  # not a frame: not hashed, not walked
    (frames / "notes" / "big.bin").write_bytes(b"y" * 5000)
    assert len(path_digest(frames, 5000)) == 64
    with pytest.raises(LiveSketchError, match="holds '1.png', which is larger than 1000 bytes"):
        path_digest(frames, 1000)
    os.mkfifo(frames / "2.png")  # a frame that would block the reader: refused, never opened
    with pytest.raises(LiveSketchError, match="holds '2.png', which is not a regular file"):
        path_digest(frames)


@pytest.mark.parametrize(
    "line, message",
    [
        ("[" * 200_000 + "]" * 200_000, "nested too deeply"),
        ('{"sketch": "x.svg", "prompt": "p", "steps": ' + "7" * 5000 + "}", "a number with too many digits"),
        ({**LINE, "steps": 10**400}, "steps must be a whole number"),
        ({**LINE, "motion": 10**400}, "motion must be a number"),
        ({**LINE, "betas": [10**400, 0.9]}, "betas must be a list of 2 numbers"),
        ({**LINE, "sketch": "fish\u0000.svg"}, "is not a usable path"),
        ({**LINE, "sketch": "~no-such-user-here/fish.svg"}, "is not a usable path"),
    ],
    ids=["200k-deep", "5000-digits", "400-digit-steps", "400-digit-motion", "400-digit-beta", "nul", "unknown-user"],
)
def test_hostile_jobs_lines_are_one_line_errors(tmp_path, capsys, line, message):
    jobs = write_jobs(tmp_path / "jobs.jsonl", [line])
    assert main(["batch", str(jobs), "-o", str(tmp_path / "out")]) == 2
    err = one_error_line(capsys.readouterr().err)
    assert "line 1 (job 0)" in err and message in err
    assert len(err) < 1000  # the message shows at most the start of a hostile value


@pytest.mark.parametrize("out", ["file", "/proc/version", "under-a-file"])
def test_an_output_folder_that_cannot_be_one_is_a_one_line_error(tmp_path, capsys, out):
    if out == "file":
        out = str(tmp_path / "taken")
        Path(out).write_text("a file", encoding="utf-8")
    elif out == "under-a-file":
        (tmp_path / "taken").write_text("a file", encoding="utf-8")
        out = str(tmp_path / "taken" / "out")
    elif not Path(out).exists():
        pytest.skip(f"{out} does not exist here")
    jobs = write_jobs(tmp_path / "jobs.jsonl", [LINE])
    assert main(["batch", str(jobs), "-o", out]) == 2
    err = one_error_line(capsys.readouterr().err)
    assert "output folder" in err and "-o" in err


@pytest.mark.timeout(90)  # Ray itself would retry for minutes: the safety net is far above the expected second
@pytest.mark.parametrize("how", ["--ray", "RAY_ADDRESS"])
def test_a_ray_address_where_nothing_listens_fails_fast_in_one_line(tmp_path, capsys, monkeypatch, how):
    ray = pytest.importorskip("ray")
    if ray.is_initialized():
        pytest.skip("this process is joined to a cluster already")
    jobs = write_jobs(tmp_path / "jobs.jsonl", [LINE])
    address = "127.0.0.1:1"  # loopback, port 1: nothing listens there
    if how == "--ray":
        argv = ["--ray", address]
    else:
        monkeypatch.setenv("RAY_ADDRESS", address)
        argv = ["--ray", "auto"]
    assert main(["batch", str(jobs), "-o", str(tmp_path / "out"), *argv]) == 2
    err = one_error_line(capsys.readouterr().err)
    assert f"nothing answers at the Ray cluster address '{address}'" in err
    assert not ray.is_initialized()
