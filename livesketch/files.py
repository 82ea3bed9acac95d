"""Reading a user's files with a size cap, and writing an output folder without following links.

Inputs: :func:`read_capped` reads only regular files and at most a cap, so a path that names
``/dev/zero``, a FIFO or ``/`` costs neither memory nor a hang; it opens without blocking and
checks the opened file again, so a name swapped after the check is caught too.

Outputs: a folder livesketch writes (a batch's OUT, a suite's results) is its own, and a symbolic
link inside it (planted there, or left by hand) must never carry a read, a write or a delete
outside it. :func:`write_replacing` writes a temporary file it creates itself (``O_EXCL``,
``O_NOFOLLOW``) and renames it over the name, which replaces a link instead of writing through it;
:func:`read_inside` refuses a link anywhere below the folder; :func:`remove` deletes a link, never
what it points at; :func:`real_folder` swaps a link for a real folder.
"""

from __future__ import annotations

import os
import shutil
import stat
from pathlib import Path

from livesketch.errors import LiveSketchError

_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)


class UnreadableFile(LiveSketchError):
    """A path that is not a regular file within the cap; the message completes "the X <path> ..."."""


def _size(max_bytes: int) -> str:
    """The cap as a person reads it."""
    return f"{max_bytes / 1e6:.1f} MB" if max_bytes >= 100_000 else f"{max_bytes} bytes"


def _check(info: os.stat_result, max_bytes: int) -> None:
    """Refuse anything but a regular file of at most ``max_bytes`` (a device, FIFO, folder, socket)."""
    if not stat.S_ISREG(info.st_mode):
        raise UnreadableFile("is not a regular file")
    if info.st_size > max_bytes:
        raise UnreadableFile(f"is larger than {_size(max_bytes)}")


def _stat(path: str | Path, follow: bool) -> os.stat_result:
    """What ``path`` is, or UnreadableFile saying why it cannot be known."""
    try:
        return os.stat(path) if follow else os.lstat(path)
    except FileNotFoundError:
        raise UnreadableFile("does not exist") from None
    except (OSError, ValueError) as exc:  # a name too long, a NUL in it, no permission
        raise UnreadableFile(f"cannot be read ({_why(exc)})") from None


def check_regular(path: str | Path, max_bytes: int) -> None:
    """UnreadableFile unless ``path`` is (or links to) a regular file of at most ``max_bytes``."""
    _check(_stat(path, True), max_bytes)


def _open_regular(path: str | Path, max_bytes: int, follow: bool):
    """``path`` opened for reading once it is known to be a regular file within the cap."""
    _check(_stat(path, follow), max_bytes)  # a device or FIFO is never opened
    try:
        fd = os.open(path, os.O_RDONLY | _NONBLOCK | _CLOEXEC | (0 if follow else _NOFOLLOW))
    except (OSError, ValueError) as exc:
        raise UnreadableFile(f"cannot be read ({_why(exc)})") from None
    f = open(fd, "rb", closefd=True)
    try:
        _check(os.fstat(f.fileno()), max_bytes)  # what was opened, not what the name meant a moment ago
    except BaseException:
        f.close()
        raise
    return f


def _chunks(f, max_bytes: int):
    """The file's bytes a megabyte at a time; UnreadableFile once more than ``max_bytes`` came."""
    total = 0
    try:
        while chunk := f.read(1 << 20):
            total += len(chunk)
            if total > max_bytes:
                raise UnreadableFile(f"is larger than {_size(max_bytes)}")
            yield chunk
    except OSError as exc:
        raise UnreadableFile(f"cannot be read ({_why(exc)})") from None


def read_capped(path: str | Path, max_bytes: int, *, follow: bool = True) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes``; UnreadableFile otherwise.

    ``follow=False`` also refuses a link at ``path`` itself (:func:`read_inside` checks the folders above it).
    """
    with _open_regular(path, max_bytes, follow) as f:
        return b"".join(_chunks(f, max_bytes))


def hash_capped(h, path: str | Path, max_bytes: int) -> None:
    """Feed the bytes of the regular file ``path`` (at most ``max_bytes``) to the hash ``h``, a chunk at a time."""
    with _open_regular(path, max_bytes, True) as f:
        for chunk in _chunks(f, max_bytes):
            h.update(chunk)


def _why(exc: BaseException) -> str:
    """The operating system's words for a failure, without the path (the caller names it)."""
    errno = getattr(exc, "errno", None)
    return os.strerror(errno) if errno else type(exc).__name__


def has_link(root: Path, path: Path) -> bool:
    """Whether ``path`` or a folder between ``root`` and it is a symbolic link (``root`` is the user's choice)."""
    current = root
    for part in path.relative_to(root).parts:
        current = current / part
        if current.is_symlink():
            return True
    return False


def read_inside(root: Path, path: Path, max_bytes: int) -> bytes | None:
    """The bytes of a file livesketch wrote below ``root``; None when it is missing, behind a link,
    not a regular file or over ``max_bytes`` (then it is not one of ours: never read outside)."""
    if has_link(root, path):
        return None
    try:
        return read_capped(path, max_bytes, follow=False)
    except UnreadableFile:
        return None


def remove(path: Path) -> None:
    """Delete ``path``: a link itself (never its target), a file, or a folder tree (links in it unlinked)."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def real_folder(path: Path) -> Path:
    """``path`` as a real folder: a link there is removed (its target is kept), a missing folder made."""
    if path.is_symlink():
        path.unlink()
    path.mkdir(exist_ok=True)
    return path


def write_replacing(path: Path, data: str | bytes) -> None:
    """Write ``path`` through a temporary file created here and a rename: readers never see half of it,
    and a link at ``path`` (or at the temporary name) is replaced, never written through."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.unlink(missing_ok=True)  # a link or a leftover there goes; what a link points at stays
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _CLOEXEC, 0o666)
    try:
        with open(fd, "wb", closefd=True) as f:
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
