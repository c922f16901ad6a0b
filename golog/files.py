"""Writing files atomically: the one place every part of the project saves through.

A file is written to a temporary file in the same directory, flushed to disk and renamed over
the old one, so that a crash or a full disk leaves either the old file or the new one, never a
half-written one. Golog owns it because golog is the part every other part builds on (the
knowledge base's `save` was its first user).
"""
from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path


def write_atomically(path: str | os.PathLike, data: str | bytes) -> None:
    """Replace `path` with `data` (text is written as UTF-8). The file keeps the mode of the one it
    replaces; a new one gets the usual mode (0666 less the umask). An OSError names `path`, not
    the temporary file."""
    path = Path(path)
    mode = _mode_for(path)
    try:
        handle, temporary = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".",
                                             prefix=f".{path.name}.", suffix=".tmp")
    except OSError as error:
        raise OSError(error.errno, error.strerror, str(path)) from None
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data.encode("utf-8") if isinstance(data, str) else data)
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(temporary, mode)  # mkstemp creates the file private
        os.replace(temporary, path)
    except BaseException as error:
        if os.path.exists(temporary):
            os.unlink(temporary)
        if isinstance(error, OSError):
            raise OSError(error.errno, error.strerror, str(path)) from None
        raise


def _mode_for(path: Path) -> int:
    """The permission bits the written file gets: those of the file it replaces, else 0666 less
    the umask (which can only be read by setting it)."""
    try:
        return stat.S_IMODE(path.stat().st_mode)
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask
    except OSError as error:
        raise OSError(error.errno, error.strerror, str(path)) from None
