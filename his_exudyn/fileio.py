"""Atomic output files: a failed run never leaves a half-written result that looks complete.

Everything is written to a temporary file in the target folder, flushed to disk and renamed
into place (``os.replace`` is atomic on POSIX and Windows): a reader sees the old file or the
new one, never a part.  A file that cannot be written is an :class:`OutputError` (one line,
exit code 2), not a traceback.

A run that writes several files uses a :class:`ResultSet`: its ``manifest.json`` is written
last and lists every file with its size and SHA-256, so a folder holds a complete result
exactly when the manifest is present and matches (:func:`verify_result_set`).
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Iterable, Sequence

from .errors import OutputError

MANIFEST = "manifest.json"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync_path(path: str | os.PathLike, directory: bool = False) -> None:
    """Flush a file (or a folder's entries) to disk; folders cannot be opened on Windows."""
    try:
        fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0))
    except OSError:
        if directory:
            return
        raise
    try:
        os.fsync(fd)
    except OSError:
        if not directory:
            raise
    finally:
        os.close(fd)


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path next to ``path``; rename it onto ``path`` only on success.

    The temporary file is flushed to disk before the rename, so that a crash right after it
    cannot leave an empty file under the final name.  On any exception the temporary file is
    removed and ``path`` is untouched.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix,
                                   dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {_reason(exc)}") from None
    try:
        yield Path(tmp)
        try:
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; results are ordinary files
            _fsync_path(tmp)
            os.replace(tmp, path)
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {_reason(exc)}") from None
        _fsync_path(path.parent, directory=True)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json(path: str | os.PathLike, obj) -> Path:
    """Write ``obj`` as JSON atomically."""
    return write_text(path, json.dumps(obj, indent=2) + "\n")


def write_csv(path: str | os.PathLike, header: Sequence[str], rows: Iterable[Sequence]) -> Path:
    """Write a CSV table atomically; floats keep full precision (repr)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([repr(float(v)) if isinstance(v, float) else v for v in row])
    return write_text(path, buf.getvalue())


def save_figure(fig, path: str | os.PathLike, **kwargs) -> Path:
    """Save a matplotlib figure atomically (format from the suffix of ``path``)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", **kwargs)
    return path


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class ResultSet:
    """The files of one run in one folder, complete only when its manifest says so.

    ::

        with ResultSet(out, expected=["response.csv", "response.png"], info={...}) as rs:
            resp.to_csv(rs.path("response.csv"))     # any atomic writer
            plot_response(resp, rs.path("response.png"))

    On entry the folder's old manifest and the files it listed (and the ``expected`` names)
    are removed: they belong to an earlier run and are about to be replaced.  Each file is
    written atomically by its writer.  On success the manifest (names, sizes, SHA-256,
    ``info``) is written last; on an exception the files of this run are removed again, so a
    failed run leaves neither a manifest nor a mixture of old and new files.
    """

    def __init__(self, folder: str | os.PathLike, expected: Iterable[str] = (),
                 info: dict | None = None):
        self.folder = Path(folder)
        self.expected = [str(n) for n in expected]
        self.info = dict(info or {})
        self.files: list[str] = []

    def path(self, name: str) -> Path:
        """The final path of result file ``name`` (registered for the manifest)."""
        name = str(name)
        if Path(name).name != name or name in ("", ".", "..", MANIFEST):
            raise OutputError(f"result file name {name!r} must be a plain file name")
        if name not in self.files:
            self.files.append(name)
        return self.folder / name

    def __enter__(self) -> "ResultSet":
        old = []
        manifest = self.folder / MANIFEST
        with contextlib.suppress(OSError, ValueError, TypeError, AttributeError):
            listed = json.loads(manifest.read_text(encoding="utf-8")).get("files", {})
            old = [n for n in listed if isinstance(n, str) and Path(n).name == n]
        for name in [MANIFEST] + old + self.expected:
            try:
                (self.folder / name).unlink()
            except (FileNotFoundError, NotADirectoryError):
                pass   # nothing old there (the folder itself is checked by the first write)
            except IsADirectoryError:
                raise OutputError(f"cannot write {self.folder / name}: is a directory") from None
            except OSError as exc:
                raise OutputError(f"cannot replace {self.folder / name}: {_reason(exc)}") from None
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.commit()
            return False
        for name in self.files:
            with contextlib.suppress(OSError):
                (self.folder / name).unlink()
        return False

    def commit(self) -> Path:
        """Write the manifest (last); every registered file must exist."""
        entries = {}
        for name in self.files:
            p = self.folder / name
            if not p.is_file():
                raise OutputError(f"result file {p} was not written")
            entries[name] = {"bytes": p.stat().st_size, "sha256": _sha256(p)}
        return write_json(self.folder / MANIFEST,
                          {"complete": True, "files": entries, "info": self.info})


def verify_result_set(folder: str | os.PathLike) -> list[str]:
    """Names of the files of a complete result set in ``folder``.

    Raises :class:`OutputError` if the manifest is missing or a file is missing or differs
    from what the manifest records (a partial, interrupted or tampered result).
    """
    folder = Path(folder)
    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        files = manifest["files"]
    except (OSError, ValueError, KeyError, TypeError):
        raise OutputError(f"{folder}: no complete result ({MANIFEST} missing or unreadable)") from None
    for name, entry in files.items():
        p = folder / name
        if not p.is_file() or p.stat().st_size != entry.get("bytes") or _sha256(p) != entry.get("sha256"):
            raise OutputError(f"{folder}: {name} is missing or differs from {MANIFEST}")
    return list(files)
