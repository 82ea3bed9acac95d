"""Shared fixtures: the project's example sketches, the paper's sketches (when present, extra
coverage only) and a headless Debian chromium."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_SKETCHES = ROOT.parent / "shared" / "sketches" / "livesketch"
EXAMPLES = ROOT / "livesketch" / "examples"
#: the project's own many-stroke figure: the loop, fit and CLI tests run on it in every checkout
FIGURE = EXAMPLES / "cat.svg"
CHROMIUM = os.environ.get("LIVESKETCH_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def example_paths() -> list[Path]:
    """The project's example sketches, sorted (always present)."""
    return sorted(EXAMPLES.glob("*.svg"))


def shared_sketch_paths() -> list[Path]:
    """The paper's sketches, sorted; empty when ../shared is absent."""
    return sorted(SHARED_SKETCHES.glob("*.svg")) if SHARED_SKETCHES.is_dir() else []


def corpus_paths() -> list[Path]:
    """Every sketch the corpus checks run on: the examples, then the paper's when present."""
    return example_paths() + shared_sketch_paths()


@pytest.fixture(scope="session")
def browser():
    """A headless chromium driven by Playwright (skipped off CI when chromium is missing)."""
    if not (Path(CHROMIUM).exists() or shutil.which(CHROMIUM)):
        if os.environ.get("CI"):
            pytest.fail(f"chromium not found at {CHROMIUM}; .ci/run installs Debian's chromium")
        pytest.skip(f"chromium not found at {CHROMIUM}")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        yield b
        b.close()


@pytest.fixture
def one_torch_thread():
    """One torch thread for the test: oversubscribed threads on the two shared cores stall the tiny prior."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


NPM_MODULES = ROOT / ".ci" / "npm" / "node_modules"


@pytest.fixture(scope="session")
def npm_file():
    """``npm_file(relative)``: a file of an npm package that .ci/run installs under .ci/npm; the
    test skips, saying so, when it is not installed (no npm, or offline)."""

    def find(relative: str) -> Path:
        path = NPM_MODULES / relative
        if not path.is_file():
            pytest.skip(f"{relative} not installed; run the npm install line of .ci/run (needs npm)")
        return path

    return find
