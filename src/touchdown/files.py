"""Writing files so that nothing half-written is ever left behind."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from touchdown.errors import TouchdownError

_UMASK = os.umask(0)
os.umask(_UMASK)


def check_writable(path: str | os.PathLike[str]) -> Path:
    """``path`` as a Path, refusing one whose directory does not exist (one clear line)."""
    out = Path(path)
    directory = out.parent if str(out.parent) else Path(".")
    if not directory.is_dir():
        raise TouchdownError(f"cannot write {out}: directory {directory} does not exist")
    if out.is_dir():
        raise TouchdownError(f"cannot write {out}: it is a directory")
    return out


def atomic_write(path: str | os.PathLike[str], write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it to ``path``.

    The file gets the permissions of an ordinary new file (0666 less the umask). On any
    failure, interruption included, the temporary file is removed and ``path`` is untouched.
    """
    out = check_writable(path)
    fd, name = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, out)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return out
