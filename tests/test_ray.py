"""Batch jobs and the web app on a local Ray cluster (``ray.init(num_cpus=2)``), tiny prior, tiny settings.

One cluster for the module: Ray's start-up is slow on two cores.

A loaded machine: Ray starts its workers at niceness 15, so beside two CPU-bound processes they
got almost no CPU and the tests ran past their timeout. The cluster here starts them at the
test's own priority (``RAY_worker_niceness=0``), the two heavy tests have a timeout sized for a
loaded two-core box, and the kill test waits on events, not on a clock, and kills only a
worker of this test's own cluster (another test run's workers may be on the machine).
"""

from __future__ import annotations

import json
import os
import re
import signal
import threading
from pathlib import Path

import pytest
from serving import open_editor, serve

# one torch thread in this process too, as in each one-CPU Ray task: the same arithmetic, the same results
from test_app_browser import draw_strokes, one_torch_thread, run_and_wait, share_link, watch_previews  # noqa: F401

from livesketch import load_svg
from livesketch.batch import load_jobs, run_batch
from livesketch.cli import main
from livesketch.prior import make_tiny
from livesketch.webapp.config import TINY
from livesketch.webapp.runs import RunRequest, make_task

ray = pytest.importorskip("ray")

EXAMPLES = Path(__file__).resolve().parents[1] / "livesketch" / "examples"
TINY_SETTINGS = {"steps": 4, "frames": 4, "size": 32, "device": "cpu"}
HOSTILE_PROMPT = 'A fish <img src=x onerror="window.__pwned=1"> swimming.'


#: the two heavy tests on a two-core box with other work beside them (they take a minute or two alone)
LOADED_TIMEOUT_S = 900


@pytest.fixture(scope="module")
def cluster():
    with pytest.MonkeyPatch.context() as env:
        env.setenv("RAY_worker_niceness", "0")  # Ray's default, 15, starves the workers beside busy processes
        ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING", log_to_driver=False)
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return make_tiny(tmp_path_factory.mktemp("tiny"))


def write_jobs(path: Path, lines: list[dict]) -> Path:
    path.write_text("".join(json.dumps(line) + "\n" for line in lines), encoding="utf-8")
    return path


def four_jobs(tiny: Path) -> list[dict]:
    """Three animations (one with markup in its prompt) and one fit."""
    return [
        {"sketch": str(EXAMPLES / "fish.svg"), "prompt": HOSTILE_PROMPT, "prior": str(tiny), **TINY_SETTINGS},
        {
            "sketch": str(EXAMPLES / "bird.svg"),
            "prompt": "A bird flying.",
            "prior": str(tiny),
            **TINY_SETTINGS,
            "seed": 3,
        },
        {
            "sketch": str(EXAMPLES / "stick_figure.svg"),
            "prompt": "Dancing.",
            "prior": str(tiny),
            **TINY_SETTINGS,
            "loop": True,
        },
        {"sketch": str(EXAMPLES / "flower.svg"), "reference": str(EXAMPLES / "fish.svg"), **TINY_SETTINGS},
    ]


def outputs(folder: Path) -> dict[str, bytes]:
    """Every deterministic output of a job folder (run.json has timings; the videos are encodings of the frames)."""
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in [folder / "animation.svg", *sorted((folder / "frames").glob("*.svg"))]
    }


_NUMBER = re.compile(rb"-?\d+\.\d+")


def same_up_to_rounding(a: dict[str, bytes], b: dict[str, bytes], tol: float = 0.02) -> bool:
    """The same files with the same markup, every written coordinate within ``tol`` px.

    Not byte equality: a Ray worker is another process, and the same float arithmetic there can
    differ in its last bits (library kernels take paths that depend on memory alignment); a few of
    the 2-decimal coordinates then round the other way (0.01 apart, in a CI run).
    """
    if a.keys() != b.keys():
        return False
    for name in a:
        if _NUMBER.split(a[name]) != _NUMBER.split(b[name]):
            return False
        x, y = _NUMBER.findall(a[name]), _NUMBER.findall(b[name])
        if any(abs(float(u) - float(v)) > tol for u, v in zip(x, y)):
            return False
    return True


@pytest.mark.timeout(LOADED_TIMEOUT_S)
def test_a_ray_batch_equals_the_sequential_one_and_a_rerun_skips_everything(cluster, tiny, tmp_path):
    jobs = load_jobs(write_jobs(tmp_path / "jobs.jsonl", four_jobs(tiny)))
    sequential = run_batch(jobs, tmp_path / "seq")
    heard = []
    on_ray = run_batch(jobs, tmp_path / "ray", ray="auto", on_record=heard.append)
    assert [r["status"] for r in sequential] == [r["status"] for r in on_ray] == ["done"] * 4
    assert sorted(r["job"] for r in heard) == [0, 1, 2, 3]
    for i in range(4):
        assert same_up_to_rounding(outputs(tmp_path / "ray" / str(i)), outputs(tmp_path / "seq" / str(i))), i
        assert len(outputs(tmp_path / "ray" / str(i))) == 1 + 4
    assert on_ray[3]["prior"] is None and on_ray[0]["prior"] == str(tiny)
    assert {"0/animation.svg", "0/animation.gif", "0/animation.mp4", "0/run.json", "0/frames"} <= set(
        on_ray[0]["outputs"]
    )

    summary = [json.loads(line) for line in (tmp_path / "ray" / "summary.jsonl").read_text().splitlines()]
    assert [s["job"] for s in summary] == [0, 1, 2, 3] and set(summary[0]) == {
        "job",
        "status",
        "error",
        "seconds",
        "prior",
        "outputs",
    }
    page = (tmp_path / "ray" / "index.html").read_text()
    assert all(f'<img src="{i}/animation.svg"' in page for i in range(4))
    assert "<img src=x" not in page and "&lt;img src=x onerror=&quot;" in page  # the prompt is escaped

    before = {p: p.stat().st_mtime_ns for p in (tmp_path / "ray").rglob("*") if p.parent.name.isdigit()}
    again = run_batch(jobs, tmp_path / "ray", ray="auto")
    assert [r["status"] for r in again] == ["skipped"] * 4
    assert {p: p.stat().st_mtime_ns for p in before} == before  # nothing finished is rewritten


def _parent(pid: int) -> int:
    """The parent of process ``pid`` (the field after the parenthesised name in /proc/PID/stat)."""
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def _worker_pids(title: str) -> list[int]:
    """This cluster's processes whose title Ray set to ``title`` (``ray::<task>`` while a task runs).

    Only workers of this process's own raylet (a worker's parent is the raylet, the raylet's is
    this process): another test run's cluster on the same machine is never touched.
    """
    pids = []
    for entry in Path("/proc").iterdir():
        try:
            if (
                entry.name.isdigit()
                and (entry / "cmdline").read_bytes().split(b"\0")[0].startswith(title.encode())
                and _parent(_parent(int(entry.name))) == os.getpid()
            ):
                pids.append(int(entry.name))
        except (OSError, ValueError, IndexError):  # the process ended while it was looked at
            continue
    return pids


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="finds the worker process through /proc")
@pytest.mark.timeout(LOADED_TIMEOUT_S)
def test_a_worker_killed_mid_job_is_retried_and_the_job_resumes_from_its_checkpoint(cluster, tiny, tmp_path):
    line = {
        "sketch": str(EXAMPLES / "fish.svg"),
        "prompt": "A fish.",
        "prior": str(tiny),
        **TINY_SETTINGS,
        "steps": 30,
        "checkpoint_every": 3,
    }
    jobs = load_jobs(write_jobs(tmp_path / "jobs.jsonl", [line]))
    out = tmp_path / "out"
    killed, batch_over = [], threading.Event()

    def kill_after_first_checkpoint() -> None:
        """Kill the job's worker once its first checkpoint is on disk; stop when the batch is over."""
        while not batch_over.is_set() and not (out / "0").exists():
            if (out / ".partial" / "0" / "checkpoint.pt").exists():
                pids = _worker_pids("ray::run_job")
                if pids:
                    os.kill(pids[0], signal.SIGKILL)
                    killed.append(pids[0])
                    return
            batch_over.wait(0.05)

    killer = threading.Thread(target=kill_after_first_checkpoint)
    killer.start()
    try:
        (record,) = run_batch(jobs, out, ray="auto")
    finally:
        batch_over.set()
        killer.join()
    assert killed, "the worker was not killed while the job ran"
    assert record["status"] == "done", record
    run = json.loads((out / "0" / "run.json").read_text())
    assert run["resumed_from"] is not None and 3 <= run["resumed_from"] < 30
    assert run["steps_done"] == 30 and len(run["loss"]["local"]) == 30


def test_a_broken_svg_fails_with_its_reason_and_the_other_jobs_finish(cluster, tiny, tmp_path, capsys):
    broken = tmp_path / "broken.svg"
    broken.write_text('<svg xmlns="http://www.w3.org/2000/svg"><path d="M 0 0 L', encoding="utf-8")
    lines = four_jobs(tiny)[1:3]
    lines.insert(1, {"sketch": str(broken), "prompt": "Broken.", "prior": str(tiny), **TINY_SETTINGS})
    jobs = write_jobs(tmp_path / "jobs.jsonl", lines)
    assert main(["batch", str(jobs), "-o", str(tmp_path / "out"), "--ray", "auto"]) == 1  # some job failed
    assert "2 done, 0 skipped, 1 failed" in capsys.readouterr().out
    summary = [json.loads(line) for line in (tmp_path / "out" / "summary.jsonl").read_text().splitlines()]
    assert [s["status"] for s in summary] == ["done", "failed", "done"]
    assert "not well-formed XML" in summary[1]["error"] and "\n" not in summary[1]["error"]
    assert (tmp_path / "out" / "0" / "animation.svg").is_file() and (tmp_path / "out" / "2" / "animation.svg").is_file()
    assert not (tmp_path / "out" / "1").exists()
    page = (tmp_path / "out" / "index.html").read_text()
    assert "Failed" in page and "not well-formed XML" in page


@pytest.mark.browser
def test_the_web_app_on_a_ray_pool_completes_a_run_and_streams_previews(cluster, browser, tmp_path):
    # a loaded 2-core box needs minutes to start a worker process and load the prior in it
    with serve(tmp_path / "results", TINY, start_s=300, ray="auto") as (url, services):
        page = browser.new_page(viewport={"width": 1280, "height": 1000})
        open_editor(page, url)
        draw_strokes(page, 2)
        page.locator("#prompt textarea").fill("The lines are waving.")
        watch_previews(page)
        run_and_wait(page, timeout_ms=300_000)
        assert page.evaluate("window.__previews.size") >= 2
        result_id = share_link(page).rsplit("/", 1)[1][: -len(".svg")]
        assert (services.store.root / result_id / "animation.svg").is_file()  # stored by the worker
        assert not services.priors.holds(TINY, services.config.frames)  # the prior lives in the workers, not here
        page.close()

        # the queue position is the pool's, and cancel reaches the run on its worker
        sketch = load_svg(EXAMPLES / "fish.svg")
        long_run = RunRequest(sketch=sketch, prompt="A fish.", prior=TINY, steps=2000, frames=4)
        first = services.runner.submit(
            make_task(long_run, services.priors, services.store, services.config), owner="first"
        )
        second = services.runner.submit(
            make_task(long_run, services.priors, services.store, services.config), owner="second"
        )
        assert second.position == 1  # one worker on two CPUs: the first run is ahead
        assert services.runner.cancel("second")
        assert [e.kind for e in second.stream()] == ["cancelled"]
        steps = []
        for event in first.stream():
            if event.kind == "progress":
                steps.append(event.progress.step)
                services.runner.cancel("first")
        assert event.kind == "cancelled" and steps and steps[-1] < 2000  # announced at once, with no animation
