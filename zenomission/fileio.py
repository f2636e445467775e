"""Safe file writing: atomic (temp file + rename), never overwriting without ``force``."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from zenomission.errors import InputError, OutputExistsError

#: Input files larger than this are refused before parsing (bytes).
MAX_INPUT_BYTES = 16 * 1024 * 1024


def write_atomic(path: str | os.PathLike[str], data: str | bytes, force: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically and return the path.

    The data goes to a temporary file in the same folder, is flushed to disk, and is
    then renamed over ``path``. Without ``force`` an existing file is never replaced:
    the final step is a hard link, which fails if the name exists, so even a file that
    appears meanwhile is kept. Raises :class:`OutputExistsError` in that case.
    """
    target = Path(path)
    if target.exists() and not force:
        raise OutputExistsError(f"{target}: exists (use --force to overwrite it)")
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"{target}: folder {folder} does not exist")
    payload = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(payload)
            handle.flush()
            os.fsync(handle.fileno())
        move_into_place(tmp_name, target, force)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
    return target


def move_into_place(tmp: str | os.PathLike[str], target: Path, force: bool) -> None:
    """Give the finished temporary file ``tmp`` the mode a plain open() would, and rename it
    to ``target`` (a hard link without ``force``, so that an existing file is kept:
    :class:`OutputExistsError`). ``tmp`` must be in ``target``'s folder."""
    # mkstemp makes files private (0600).
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    if force:
        os.replace(tmp, target)
        return
    try:
        os.link(tmp, target)
    except FileExistsError:
        raise OutputExistsError(f"{target}: exists (use --force to overwrite it)") from None
    except OSError:
        # File systems without hard links: fall back to an exclusive check + rename.
        if target.exists():
            raise OutputExistsError(f"{target}: exists (use --force to overwrite it)") from None
        os.replace(tmp, target)
    else:
        os.unlink(tmp)


def read_text(path: str | os.PathLike[str]) -> str:
    """Read a UTF-8 text file for parsing, with a clear :class:`InputError` on failure.

    Refuses folders, missing files, files over :data:`MAX_INPUT_BYTES`, binary content
    (NUL bytes) and invalid UTF-8. A UTF-8 byte-order mark is dropped.
    """
    source = Path(path)
    if not source.exists():
        raise InputError(f"{source}: no such file")
    if source.is_dir():
        raise InputError(f"{source}: is a folder, not a file")
    try:
        size = source.stat().st_size
        if size > MAX_INPUT_BYTES:
            raise InputError(f"{source}: {size} bytes is too large for this kind of file")
        raw = source.read_bytes()
    except OSError as exc:
        raise InputError(f"{source}: cannot be read ({exc.strerror})") from None
    if b"\x00" in raw:
        raise InputError(f"{source}: is a binary file, not text")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise InputError(f"{source}:{line}: is not UTF-8 text") from None
    return text.removeprefix("\ufeff")
