"""The text-to-video prior of the page: loaded once in the job worker, kept, and explained when it fails.

Only the job worker calls :meth:`PriorProvider.get`, so loading (a download on first use) and the
GPU memory it takes are serialised with the runs. One prior is held at a time.
"""

from __future__ import annotations

import gc
import threading
from collections.abc import Callable
from pathlib import Path

from livesketch.errors import PriorError
from livesketch.webapp.config import TINY, TOY


def free_memory() -> None:
    """Return what dropped tensors held: Python's garbage and CUDA's cached blocks."""
    gc.collect()
    try:
        import torch
    except ImportError:
        return
    if torch.cuda.is_available():
        torch.cuda.empty_cache()


def hub_folder(name: str) -> Path:
    """Where the Hugging Face cache keeps the model ``name`` (it may not exist yet)."""
    from huggingface_hub import constants

    return Path(constants.HF_HUB_CACHE) / ("models--" + name.replace("/", "--"))


def folder_bytes(folder: Path) -> int:
    """Bytes of the files under ``folder`` (0 when it does not exist; files removed meanwhile count 0)."""
    total = 0
    for path in folder.rglob("*") if folder.is_dir() else ():
        try:
            total += path.stat().st_size if path.is_file() else 0
        except OSError:  # an upload expired or a download moved while counting
            pass
    return total


def watch_download(folder: Path, report: Callable[[str], None], stop: threading.Event, interval_s: float = 2.0) -> None:
    """Report how much of a download has arrived, each time ``folder`` grew, until ``stop`` is set.

    The hub client's own progress bars go to the server's terminal; this gives the page a number.
    """
    start = last = folder_bytes(folder)
    while not stop.wait(interval_s):
        size = folder_bytes(folder)
        if size > last:
            report(
                f"Downloading the prior: {(size - start) / 1e9:.2f} GB so far "
                "(ModelScope is about 5 GB; only the first use downloads)."
            )
            last = size


class PriorProvider:
    """Loads priors by name (``"toy"``, ``"tiny"``, a hub id or a local folder) and remembers failures."""

    def __init__(self, cache_dir: Path, device: str = "auto") -> None:
        self.cache_dir = Path(cache_dir)
        self.device = device
        self._held: tuple[tuple[str, int], object] | None = None
        #: the name being loaded right now (a download can take minutes), else None
        self.loading: str | None = None
        self._failures: dict[str, str] = {}
        self._lock = threading.Lock()

    def resolve(self, name: str) -> str:
        """The id or path to load for ``name``; makes the tiny checkpoint the first time it is asked for."""
        if name != TINY:
            return name
        from livesketch.prior import make_tiny

        folder = self.cache_dir / "tiny-prior"
        if not (folder / "model_index.json").is_file():
            make_tiny(folder)
        return str(folder)

    def holds(self, name: str, num_frames: int) -> bool:
        """Whether ``name`` is loaded for ``num_frames`` frames already (get() will be instant)."""
        held = self._held
        return held is not None and held[0] == (name, num_frames)

    def get(self, name: str, num_frames: int, report: Callable[[str], None] | None = None) -> object:
        """The prior ``name`` loaded for ``num_frames`` frames; ``report`` hears of download progress.

        Raises PriorError (one line), and remembers it, when the prior cannot be had.
        """
        from livesketch.prior import load_prior

        key = (name, num_frames)
        with self._lock:
            if self._held is not None and self._held[0] == key:
                return self._held[1]
            if self._held is not None:
                self._held = None  # drop the old one first: two models may not fit on the GPU together
                free_memory()
            self.loading = name
            stop = threading.Event()
            if report is not None and name not in (TINY, TOY) and not Path(name).expanduser().exists():
                threading.Thread(target=watch_download, args=(hub_folder(name), report, stop), daemon=True).start()
            try:
                prior = load_prior(self.resolve(name), device=self.device, num_frames=num_frames)
            except PriorError as exc:
                self._failures[name] = str(exc)
                raise
            except (OSError, RuntimeError) as exc:  # e.g. CUDA out of memory while moving weights
                message = (
                    f"The prior {name} could not be loaded "
                    f"({type(exc).__name__}: {(str(exc).splitlines() or [''])[0][:200]})."
                )
                self._failures[name] = message
                raise PriorError(message) from exc
            finally:
                stop.set()
                self.loading = None
            self._failures.pop(name, None)
            self._held = (key, prior)
            return prior

    def remember_failure(self, name: str, message: str | None) -> None:
        """Record why ``name`` failed to load elsewhere (a remote worker); None clears it."""
        if message is None:
            self._failures.pop(name, None)
        else:
            self._failures[name] = message

    def failure(self, name: str) -> str | None:
        """Why ``name`` last failed to load, or None when it has not failed."""
        return self._failures.get(name)
