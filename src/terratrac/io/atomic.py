"""Atomic file output: write to a hidden temporary file beside the target, then rename.

Every file terratrac writes (drive logs, tables, figures, the report) goes
through :class:`AtomicFile`, mostly by way of the context manager
:func:`atomic_path`:

- the temporary file is created in the target's directory (so the final
  :func:`os.replace` is a rename on one file system, atomic on POSIX and
  Windows), hidden (``.name.XXXX``);
- on success it gets the permissions a new file would get (``0o666`` less the
  umask; :func:`tempfile.mkstemp` creates it ``0o600``) and is renamed onto
  the target;
- on an exception it is removed and the target is left as it was.

A reader of the target therefore sees either the old file or the complete new
one, never a partial file.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from terratrac.errors import InputError

__all__ = ["AtomicFile", "atomic_path", "write_text"]


def _umask() -> int:
    """Return the process umask (reading it means setting it; it is restored at once)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


class AtomicFile:
    """A temporary file beside ``path`` that :meth:`commit` renames onto it.

    Parameters
    ----------
    path
        The destination file; its directory must exist.
    suffix
        Suffix of the temporary file (default: that of ``path``, which keeps
        tools that look at suffixes happy).

    Attributes
    ----------
    path
        The destination.
    tmp
        Where to write.

    Raises
    ------
    InputError
        The destination directory does not exist, the destination is a
        directory, or no file can be created there.
    """

    def __init__(self, path: str | Path, *, suffix: str | None = None) -> None:
        self.path = Path(path)
        source = str(self.path)
        if not self.path.parent.is_dir():
            raise InputError(f"output directory '{self.path.parent}' does not exist", source=source)
        if self.path.is_dir():
            raise InputError("is a directory", source=source)
        try:
            fd, tmp = tempfile.mkstemp(
                prefix=f".{self.path.name}.",
                suffix=self.path.suffix if suffix is None else suffix,
                dir=self.path.parent,
            )
        except OSError as err:
            raise InputError(f"cannot write here: {err.strerror}", source=source) from None
        os.close(fd)
        self.tmp = Path(tmp)
        self._done = False

    def commit(self) -> None:
        """Give the temporary file the umask's permissions and rename it onto the destination.

        On failure the temporary file is removed and the error re-raised.
        """
        if self._done:
            return
        try:
            self.tmp.chmod(0o666 & ~_umask())
            self.tmp.replace(self.path)
        except BaseException:
            self.abort()
            raise
        self._done = True

    def abort(self) -> None:
        """Remove the temporary file; the destination is left as it was."""
        if self._done:
            return
        self._done = True
        with contextlib.suppress(FileNotFoundError):
            self.tmp.unlink()


@contextlib.contextmanager
def atomic_path(path: str | Path, *, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` when the block succeeds.

    Parameters
    ----------
    path
        The destination file.
    suffix
        Suffix of the temporary file (default: that of ``path``).

    Yields
    ------
    pathlib.Path
        Where to write.

    Raises
    ------
    InputError
        The destination directory does not exist or is not writable, or the
        destination is a directory (nothing is created).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "note.txt"
    >>> with atomic_path(target) as tmp:
    ...     _ = tmp.write_text("done")
    ...     target.exists()
    False
    >>> target.read_text()
    'done'
    """
    target = AtomicFile(path, suffix=suffix)
    try:
        yield target.tmp
    except BaseException:
        target.abort()
        raise
    target.commit()


def write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically, UTF-8 encoded.

    Parameters
    ----------
    path
        The destination file.
    text
        Its content.
    """
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
