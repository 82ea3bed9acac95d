"""The server as a process: an unusable results folder, SIGKILL while a result is written, SIGTERM
with a run's event stream open, SIGKILL mid-run and a restart that resumes the run, two instances on one host.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from livesketch.webapp.results import ResultStore
from livesketch.webapp.ui import EXAMPLES

ROOT = Path(__file__).resolve().parents[1]


def _env() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "GRADIO_TEMP_DIR"}
    env.update(OMP_NUM_THREADS="1", HF_HUB_OFFLINE="1", PYTHONPATH=str(ROOT))
    return env


def test_an_unusable_results_folder_stops_the_server_with_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    done = subprocess.run(
        [sys.executable, "app.py", "--prior", "tiny", "--results-dir", str(blocker / "results")],
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert (
        done.stderr.startswith("error: the results folder")
        and "pass --results-dir with a writable folder" in done.stderr
    )


SAVE_AND_HANG = """
import sys, time
import numpy as np
import livesketch
from livesketch.export import video
from livesketch.webapp.results import ResultStore

def hang(*args, **kwargs):  # the GIF is next: animation.svg and frames/ are on disk
    print("WRITING", flush=True)
    time.sleep(120)

video.write_gif = hang
store = ResultStore(sys.argv[1])
sketch = livesketch.Sketch.from_strokes([np.array([[20, 20], [60, 30], [90, 70], [120, 110]], float)])
store.save(livesketch.static_animation(sketch, 3))
"""


def test_a_result_killed_mid_write_is_never_served(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-c", SAVE_AND_HANG, str(tmp_path)], cwd=ROOT, env=_env(), stdout=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout.readline().strip() == "WRITING"
        (partial,) = (tmp_path / "runs").iterdir()
        assert (partial / "animation.svg").is_file()
        assert list((tmp_path / "a").iterdir()) == []  # not published while being written
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    store = ResultStore(tmp_path)  # the restart
    assert list(store.runs.iterdir()) == [] and list(store.root.iterdir()) == []


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_sigterm_with_an_open_event_stream_exits_soon_and_keeps_the_checkpoint(tmp_path):
    from gradio_client import Client

    port = _free_port()
    results = tmp_path / "results"
    log = open(tmp_path / "server.log", "w")
    proc = subprocess.Popen(
        [sys.executable, "app.py", "--prior", "tiny", "--port", str(port), "--results-dir", str(results)],
        cwd=ROOT,
        env=_env(),
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 240  # a loaded 2-core box; idle, start-up takes seconds
        while True:
            assert proc.poll() is None and time.monotonic() < deadline, (tmp_path / "server.log").read_text()
            try:
                if httpx.get(url + "/", timeout=2).status_code == 200:
                    break
            except httpx.HTTPError:
                time.sleep(0.3)
        svg = (EXAMPLES / "fish.svg").read_text(encoding="utf-8")  # 24 frames: the prior warmed up at start
        job = Client(url, verbose=False).submit(
            svg, "A fish swimming.", "default", None, 0.5, 1.0, 0.01, 0.05, 0.1, 1000, 24, 8, 1, False, api_name="/run"
        )
        while not any("Optimising" in str(out[0]) for out in job.outputs()):  # the run has started, its stream is open
            assert not job.done() and time.monotonic() < deadline, job.outputs()
            time.sleep(0.2)
        proc.send_signal(signal.SIGTERM)
        stopped = time.monotonic()
        code = proc.wait(timeout=60)  # before the fix it never exited while the stream was open
        print(json.dumps({"exit_after_sigterm_s": round(time.monotonic() - stopped, 1)}))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        log.close()
    assert code == 0, (tmp_path / "server.log").read_text()
    checkpoints = list((results / "runs").glob("*/checkpoint.pt"))
    assert len(checkpoints) == 1, (tmp_path / "server.log").read_text()
    assert list((results / "a").iterdir()) == []  # a stopped run is not published as a result
    ResultStore(results)  # the next start-up keeps it
    assert checkpoints[0].is_file()


def _serve(args: list[str], log_path: Path) -> subprocess.Popen:
    """``python ARGS`` in the repository, its output appended to ``log_path``."""
    with open(log_path, "a") as log:
        return subprocess.Popen([sys.executable, *args], cwd=ROOT, env=_env(), stdout=log, stderr=subprocess.STDOUT)


def _start(results: Path, log_path: Path, env: dict) -> tuple[subprocess.Popen, str]:
    port = _free_port()
    log = open(log_path, "w")
    proc = subprocess.Popen(
        [sys.executable, "app.py", "--prior", "tiny", "--port", str(port), "--results-dir", str(results)],
        cwd=ROOT,
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
    )
    log.close()
    return proc, f"http://127.0.0.1:{port}"


def _wait_up(proc: subprocess.Popen, url: str, log_path: Path) -> None:
    deadline = time.monotonic() + 240
    while True:
        assert proc.poll() is None and time.monotonic() < deadline, log_path.read_text()
        try:
            if httpx.get(url + "/", timeout=2).status_code == 200:
                return
        except httpx.HTTPError:
            time.sleep(0.3)


def _reopen(page, url: str, tries: int = 5) -> None:
    """Open ``url`` in ``page`` as its user would once the restarted server answers.

    Gradio's page may be reloading itself at that moment: an event broken by the kill shows
    "Connection Lost", then the page asks the server every 2 s whether it is back and calls
    ``location.reload()`` when it is. A navigation from the test that lands in the middle of that
    one fails ("Not attached to an active page", in a CI run); the next try finds the page settled.
    """
    from playwright.sync_api import Error

    for attempt in range(tries):
        try:
            page.goto(url)
            return
        except Error:
            if attempt == tries - 1:
                raise
            time.sleep(1)


@pytest.mark.timeout(600)  # two start-ups and a run: minutes on a loaded 2-core box, ~40 s idle
def test_a_run_survives_a_server_killed_with_sigkill_and_the_page_gets_its_result(browser, tmp_path):
    from playwright.sync_api import expect
    from serving import open_editor
    from test_app_browser import WAIT, start_run

    port, results, log_path = _free_port(), tmp_path / "results", tmp_path / "server.log"
    url = f"http://127.0.0.1:{port}"
    args = ["tests/serving.py", str(results), str(port), "checkpoint_every=5", "preview_every=5"]
    proc = _serve(args, log_path)
    page = browser.new_page(viewport={"width": 1280, "height": 1000})
    try:
        _wait_up(proc, url, log_path)
        open_editor(page, url)
        start_run(page, 30)
        expect(page.locator("#progress progress")).to_be_visible(timeout=60_000)
        expect(page).to_have_url(re.compile(r"\?run=[A-Za-z0-9_-]{22}$"), timeout=WAIT)
        run_id = page.url.rsplit("=", 1)[1]
        deadline = time.monotonic() + 120
        while not list((results / "runs").glob("*/checkpoint.pt")):  # a checkpoint to resume from
            assert time.monotonic() < deadline, log_path.read_text()
            time.sleep(0.1)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)

        proc = _serve(args, log_path)  # the same results folder and port
        _wait_up(proc, url, log_path)
        _reopen(page, f"{url}/?run={run_id}")
        expect(page.locator("#result img")).to_be_visible(timeout=400_000)
        progress = page.locator("#progress").inner_text()
        assert "step 30 / 30" in progress and "resumed from step" in progress, progress
        resumed_from = int(progress.split("resumed from step ")[1].split()[0])
        assert resumed_from >= 5 and resumed_from % 5 == 0  # from the checkpoint, not from the start
        row = page.locator(f'#my-runs li[data-run="{run_id}"]')
        expect(row).to_have_attribute("data-state", "done", timeout=WAIT)
    finally:
        page.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_two_instances_on_one_host_do_not_break_each_others_examples(tmp_path, browser):
    """Both servers share the host's temp folder; stopping one must leave the other's example files."""
    from playwright.sync_api import expect

    shared_tmp = tmp_path / "host-tmp"  # the system temp folder both would otherwise share
    shared_tmp.mkdir()
    env = {**_env(), "TMPDIR": str(shared_tmp)}
    a_results, b_results = tmp_path / "a", tmp_path / "b"
    a, a_url = _start(a_results, tmp_path / "a.log", env)
    b, b_url = _start(b_results, tmp_path / "b.log", env)
    try:
        _wait_up(a, a_url, tmp_path / "a.log")
        _wait_up(b, b_url, tmp_path / "b.log")
        b.send_signal(signal.SIGTERM)  # B cleans up on the way out
        assert b.wait(timeout=60) == 0, (tmp_path / "b.log").read_text()
        assert list(a_results.glob("uploads/**/fish.svg")), "A's examples live under A's results folder"
        page = browser.new_page(viewport={"width": 1280, "height": 1000})
        page.goto(a_url)
        rows = page.locator("#examples tbody tr")
        expect(rows.first).to_be_visible(timeout=30_000)
        rows.filter(has_text="A fish swimming").first.click()
        expect(page.locator("#upload-info")).to_contain_text("Loaded into the editor", timeout=30_000)
        expect(page.locator("#sketch-editor .ls-status")).to_contain_text("7 strokes", timeout=30_000)
        body = page.locator("body").inner_text()
        assert "Errno" not in body and "No such file" not in body and str(tmp_path) not in body
        page.close()
    finally:
        for proc in (a, b):
            if proc.poll() is None:
                proc.kill()
                proc.wait()
