"""The wheel works on its own: built from this checkout, installed into a fresh virtual environment,
``python -m livesketch.webapp`` run outside the repository serves the page with the editor.

In the repository livesketch/webapp/static is a link to the top-level static/; the wheel must hold
the files themselves. Without the ``app`` or ``ray`` extra the server stops with one line naming it.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import httpx
import pytest

ROOT = Path(__file__).resolve().parents[1]
STATIC = ("editor.js", "editor.css", "numbers.js", "copy.js", "reveal.js")
#: what a build neither needs nor may pick up (a stale build/ would put deleted modules in the wheel)
NOT_SOURCES = shutil.ignore_patterns(
    ".git", "build", "dist", "*.egg-info", "__pycache__", ".venv", ".pytest_cache", "results", "out"
)


def _env() -> dict:
    """This environment without anything pointing Python at the repository."""
    env = {k: v for k, v in os.environ.items() if k not in ("GRADIO_TEMP_DIR", "PYTHONPATH")}
    env.update(OMP_NUM_THREADS="1", HF_HUB_OFFLINE="1", PYTHONNOUSERSITE="1")
    return env


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _build_wheel(tmp: Path) -> Path:
    """The wheel of a copy of this checkout (links kept as links, as git checks them out)."""
    source = tmp / "src"
    shutil.copytree(ROOT, source, symlinks=True, ignore=NOT_SOURCES)
    assert (source / "livesketch" / "webapp" / "static").is_symlink()
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", ".", "--no-deps", "--no-build-isolation", "-w", str(tmp / "dist"), "-q"],
        cwd=source,
        env=_env(),
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
    )
    (wheel,) = (tmp / "dist").glob("livesketch-*.whl")
    return wheel


@pytest.mark.timeout(400)  # the build and a venv take seconds; the server's start-up most of the rest
def test_the_wheel_ships_the_editor_and_serves_it_from_a_fresh_venv(tmp_path):
    wheel = _build_wheel(tmp_path)
    with zipfile.ZipFile(wheel) as zf:
        names = zf.namelist()
        assert not [n for n in names if n.split("/")[0] in ("research", "tests", "static")], names
        for name in STATIC:
            info = zf.getinfo(f"livesketch/webapp/static/{name}")
            assert (info.external_attr >> 16) & 0o170000 != 0o120000, f"{name} is a link in the wheel"
            assert zf.read(info) == (ROOT / "static" / name).read_bytes()
        metadata = zf.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    required = [line for line in metadata.splitlines() if line.startswith("Requires-Dist:") and "extra ==" not in line]
    assert not [line for line in required if "ray" in line or "gradio" in line], required
    assert 'ray==2.61.0; extra == "ray"' in metadata and 'gradio==6.33.0; extra == "app"' in metadata

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True, timeout=120)
    python = str(venv / "bin" / "python")
    # --force-reinstall: the checkout's editable install of the same version is visible from the venv
    subprocess.run(
        [python, "-m", "pip", "install", "--no-deps", "--no-index", "--force-reinstall", "-q", str(wheel)],
        cwd=tmp_path,
        env=_env(),
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
    )
    where = subprocess.run(
        [
            python,
            "-c",
            "import livesketch, pathlib; p = pathlib.Path(livesketch.__file__).parent; "
            "print(p); print((p / 'webapp' / 'static').is_symlink())",
        ],
        cwd=tmp_path,
        env=_env(),
        check=True,
        capture_output=True,
        text=True,
        timeout=120,
    ).stdout.split()
    assert Path(where[0]).is_relative_to(venv), where  # the wheel's copy, not the checkout
    assert where[1] == "False"

    port = _free_port()
    url = f"http://127.0.0.1:{port}"
    log_path = tmp_path / "server.log"
    with open(log_path, "w") as log:
        proc = subprocess.Popen(
            [
                python,
                "-m",
                "livesketch.webapp",
                "--prior",
                "tiny",
                "--host",
                "127.0.0.1",
                "--port",
                str(port),
                "--results-dir",
                str(tmp_path / "results"),
            ],
            cwd=tmp_path,
            env=_env(),
            stdout=log,
            stderr=subprocess.STDOUT,
        )
    try:
        deadline = time.monotonic() + 120
        while True:
            assert proc.poll() is None and time.monotonic() < deadline, log_path.read_text()
            try:
                page = httpx.get(url + "/", timeout=2)
                if page.status_code == 200:
                    break
            except httpx.HTTPError:
                time.sleep(0.3)
        # The editor reaches the browser inline: editor.js as the editor's js_on_load, editor.css in
        # the page's css, numbers.js and copy.js as the page's load scripts, reveal.js after an upload
        # (all in Gradio's config).
        assert 'class=\\"ls-editor\\"' in page.text or 'class="ls-editor"' in page.text
        first_line = (ROOT / "static" / "editor.js").read_text(encoding="utf-8").splitlines()[0]
        assert json.dumps(first_line)[1:-1] in page.text  # the page carries the config; /config is the exact copy
        config = httpx.get(url + "/config", timeout=30).json()
        scripts = [c.get("props", {}).get("js_on_load") for c in config["components"]]
        assert (ROOT / "static" / "editor.js").read_text(encoding="utf-8") in scripts
        assert (ROOT / "static" / "editor.css").read_text(encoding="utf-8").strip() in config["css"]
        for script in ("numbers.js", "copy.js", "reveal.js"):
            text = (ROOT / "static" / script).read_text(encoding="utf-8").strip()
            assert json.dumps(text)[1:-1] in json.dumps(config["dependencies"]), script
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


@pytest.mark.parametrize(
    "missing, flags, extra",
    [("gradio", [], "pip install livesketch[app]"), ("ray", ["--ray", "auto"], "pip install livesketch[ray]")],
)
def test_without_an_extra_the_server_stops_with_one_line_naming_it(tmp_path, missing, flags, extra):
    hide = (
        f"import runpy, sys; sys.modules[{missing!r}] = None; "
        "runpy.run_module('livesketch.webapp', run_name='__main__')"
    )
    done = subprocess.run(
        [
            sys.executable,
            "-c",
            hide,
            "--prior",
            "tiny",
            "--port",
            str(_free_port()),
            "--results-dir",
            str(tmp_path / "results"),
            *flags,
        ],
        cwd=ROOT,
        env={**_env(), "PYTHONPATH": str(ROOT)},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.startswith("error: ") and extra in done.stderr
