"""Writing files: atomically, a result's files all together or not at all, only over a user's
regular file, and over one only when asked.

One file. :func:`atomic_write` writes into a temporary file in the target's folder, flushes it to
disk (``fsync``) and renames it into place, so an interrupted run never leaves a half-written file
under the final name. Without ``overwrite`` the last step is a hard link, which fails when the name
exists, so two writers racing for one name cannot both succeed and neither replaces the other's
file (on a file system without hard links, a check and a rename).

A set of files (a result's summary, ledger, time series, parameters and figures) is a transaction,
:func:`output_set`: every file is first written into a staging folder, and only when the last one
is complete on disk do they appear in the target.

- A new target folder: the staging folder is made beside it and renamed onto it in one step (a
  folder renamed onto an empty folder replaces it), so a reader sees an empty folder or the whole
  result, never part of it.
- An existing folder (other files of the user, or an older result replaced with ``--force``): the
  staging folder is made inside it (hidden, ``.tractive-staging-*``) and the files are renamed in
  one by one. A rename within one file system writes no data, so a full disk cannot stop it
  half-way; a reader looking during those microseconds may see some old and some new files, the
  price of leaving the rest of the folder alone.
- A failure before that (a full disk, Ctrl-C, an error while drawing a figure) removes the staging
  folder, and a folder the run created, and the target is as it was: a rerun is not refused.

Why a staging folder and not per-file atomic writes under a lock with a completion marker: the
marker protects only the readers that know to look for it, while people, spreadsheets and scripts
read ``summary.json`` directly; and a run stopped half-way would still leave files under their
final names, which the rerun then refuses to replace ("already exists"). With the staging folder
the half result never has the final names at all.

Locks. The target folder is locked with ``flock(2)`` (exclusive, not waiting) from the check of
the names to the last rename, and a sweep holds the lock of its folder for the whole run
(:func:`folder_lock`); a second writer into the same folder is refused with a message instead of
mixing its files with the first's. The lock belongs to the open folder in the kernel, so it goes
with the process: a killed run leaves no stale lock behind. Where ``flock`` is not available (not
POSIX, or a file system that refuses it) files are still written atomically, but not locked.

Only regular files are replaced. A name to be written that exists as a symbolic link, a folder, a
device or a pipe is refused even with ``overwrite``: the checks use ``lstat`` (and the folder's
descriptor), so nothing inside the target is followed through a link, and ``os.replace`` never
swaps a device node or a link for a file. The target folder itself may be a link the user gave.
"""

from __future__ import annotations

import errno
import json
import math
import os
import shutil
import stat
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from tractive._checks import check_flag, describe_value
from tractive.errors import InvalidInputError

try:  # POSIX; elsewhere folders are not locked
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

__all__ = ["as_path", "describe_path", "prepare_output_dir", "atomic_write", "write_json", "jsonable", "output_set", "folder_lock",
           "check_replaceable", "check_not_inputs", "check_report_file", "check_finite_table", "os_error",
           "special_file_kind"]

_STAGING = "tractive-staging-"
# errors of os.link on a file system that has no hard links: then a check and a rename
_NO_LINKS = {errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EXDEV, errno.EMLINK, errno.ENOSYS, errno.EACCES}


def describe_path(path: Any, limit: int = 120) -> str:
    """A path for a message: printable, one line, at most ``limit`` characters (the middle cut out)."""
    try:
        text = str(path)
    except Exception:  # noqa: BLE001 - a message must never fail
        return "<path>"
    s = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return s if len(s) <= limit else f"{s[: limit // 2 - 2]}...{s[-(limit // 2 - 2):]}"


def as_path(value: Any, what: str = "path") -> Path:
    """``value`` as a :class:`~pathlib.Path`: a ``str`` or an ``os.PathLike``; anything else (a number,
    ``None``, a table) is refused naming ``what``, instead of a ``TypeError`` from inside pathlib."""
    if isinstance(value, (str, os.PathLike)):
        try:
            return Path(value)
        except TypeError:  # an os.PathLike whose __fspath__ gives bytes
            pass
    raise InvalidInputError(f"{what} must be a file path (a str or pathlib.Path), got {type(value).__name__}: "
                            f"{describe_value(value, 60)}")


def os_error(exc: OSError, action: str, path) -> InvalidInputError:
    """A one-line :class:`InvalidInputError` for an ``OSError`` while doing ``action`` on ``path``."""
    if exc.errno == errno.ENAMETOOLONG:
        reason = "the name or path is too long (the system allows 255 bytes a name, 4096 a path)"
    elif exc.errno == errno.ENOSPC:
        reason = "no space left on the device"
    else:
        reason = " ".join(str(exc.strerror or exc).split())
    return InvalidInputError(f"cannot {action} {describe_path(path)}: {reason}")


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISLNK, "symbolic link"), (stat.S_ISDIR, "folder"), (stat.S_ISCHR, "device"),
                       (stat.S_ISBLK, "device"), (stat.S_ISFIFO, "named pipe"), (stat.S_ISSOCK, "socket")):
        if test(mode):
            return name
    return "special file"


def _lstat(name, dir_fd: int | None = None):
    """``os.lstat`` of ``name`` (relative to ``dir_fd``), or None when there is nothing there."""
    try:
        return os.lstat(name, dir_fd=dir_fd)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as exc:
        raise os_error(exc, "look at", name) from None


def special_file_kind(path) -> str | None:
    """What an input path is when it is neither a regular file nor absent (links followed): 'folder',
    'device', 'named pipe' (whose reading would wait for a writer), 'socket'; else None."""
    try:
        st = os.stat(os.fspath(path))
    except (OSError, ValueError, TypeError):  # absent, a name too long, a NUL: the reader says so
        return None
    return None if stat.S_ISREG(st.st_mode) else _kind(st.st_mode)


def check_replaceable(path, *, overwrite: bool, dir_fd: int | None = None, label=None) -> bool:
    """Refuse ``path`` as the name of a file to write if something other than a regular file is
    there (always) or a regular file is there and ``overwrite`` is false. Returns whether it exists.

    ``path`` is relative to the folder descriptor ``dir_fd`` when given; ``label`` names it in
    messages. Links are not followed.
    """
    check_flag("overwrite", overwrite)
    label = path if label is None else label
    st = _lstat(path, dir_fd)
    if st is None:
        return False
    if not stat.S_ISREG(st.st_mode):
        raise InvalidInputError(f"{describe_path(label)} is a {_kind(st.st_mode)}, not a regular file; tractive "
                                "replaces only regular files and never writes through a link: remove it or choose "
                                "another name")
    if not overwrite:
        raise InvalidInputError(f"{describe_path(label)} exists; pass --force (overwrite=True) to replace it")
    return True


def check_not_inputs(outputs, inputs, *, option: str = "--out") -> None:
    """Refuse an output file that is one of the run's input files (the same file, by any path)."""
    for out in outputs:
        for inp in inputs:
            try:
                same = os.path.samefile(out, inp)
            except (OSError, ValueError, TypeError):  # one of them does not exist (or is no path): not the same
                same = False
            if same:
                raise InvalidInputError(f"{option} {describe_path(out)} is one of the run's inputs "
                                        f"({describe_path(inp)}); write the result to another file")


#: Suffixes of the files a result folder holds (summary, ledger, time series, figures, range, reports).
RESULT_SUFFIXES = (".json", ".csv", ".parquet", ".png")


def check_report_file(path, *, overwrite: bool, inputs=(), out_dirs=(), option: str = "--html") -> None:
    """Refuse, before a run, a report file it must not write: one that exists (unless
    ``overwrite``) or is anything but a regular file, one of the run's ``inputs``, or a file of a
    result folder among ``out_dirs`` named as a result file (:data:`RESULT_SUFFIXES`), which the
    report would replace."""
    path = as_path(path, option)
    check_replaceable(path, overwrite=overwrite)
    check_not_inputs([path], inputs, option=option)
    p = Path(os.fspath(path))
    folder = p.parent
    if folder.is_dir() and not os.access(folder, os.W_OK | os.X_OK):  # found now, not after the run's results
        raise InvalidInputError(f"{option} {describe_path(p)}: folder {describe_path(folder)} is not writable")
    if p.suffix.lower() not in RESULT_SUFFIXES:
        return
    for out in out_dirs:
        if out is not None and os.path.realpath(p.parent) == os.path.realpath(os.fspath(out)):
            raise InvalidInputError(f"{option} {describe_path(p)} would replace a file of the result in "
                                    f"{describe_path(out)} (its {', '.join(RESULT_SUFFIXES)} files); give the report "
                                    "a name ending in .html")


def _check_folder(out: Path) -> None:
    try:
        if out.exists() and not out.is_dir():
            raise InvalidInputError(f"output folder {describe_path(out)} exists and is not a folder")
    except OSError as exc:
        raise os_error(exc, "use output folder", out) from None


def prepare_output_dir(out_dir, names, *, overwrite: bool = False, link_ok: bool = True) -> Path:
    """Create ``out_dir`` if needed and check that none of ``names`` would be replaced.

    ``link_ok=False`` for a folder inside another target (a sweep's report folder): then a
    symbolic link there is refused, not followed.

    Raises
    ------
    InvalidInputError
        If the folder cannot be created or written to, if it is a file (or a link and not
        ``link_ok``), if one of ``names`` is there as anything but a regular file, or if one is
        there and ``overwrite`` is false.
    """
    out = as_path(out_dir, "output folder")
    check_flag("overwrite", overwrite)
    if not link_ok and out.is_symlink():
        raise InvalidInputError(f"{describe_path(out)} is a symbolic link, not a folder; tractive writes nothing "
                                "through it: remove it or choose another folder")
    _check_folder(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise os_error(exc, "create output folder", out) from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InvalidInputError(f"output folder {describe_path(out)} is not writable")
    existing = [n for n in names if check_replaceable(out / n, overwrite=True)]
    if existing and not overwrite:
        raise InvalidInputError(
            f"{describe_path(out)} already holds {', '.join(existing)}; choose another folder or pass --force "
            "(overwrite=True) to replace them"
        )
    return out


def _place(src: str, dst: str, *, overwrite: bool, src_fd: int | None = None, dst_fd: int | None = None,
           label=None) -> None:
    """Rename the finished file ``src`` to ``dst``: over a regular file with ``overwrite``, else
    only if ``dst`` does not exist (a hard link, which cannot replace anything)."""
    if overwrite:
        check_replaceable(dst, overwrite=True, dir_fd=dst_fd, label=label)
        os.replace(src, dst, src_dir_fd=src_fd, dst_dir_fd=dst_fd)
        return
    try:
        os.link(src, dst, src_dir_fd=src_fd, dst_dir_fd=dst_fd, follow_symlinks=False)
    except FileExistsError:
        raise InvalidInputError(f"{describe_path(label or dst)} exists; pass --force (overwrite=True) to "
                                "replace it") from None
    except OSError as exc:
        if exc.errno not in _NO_LINKS:
            raise
        check_replaceable(dst, overwrite=False, dir_fd=dst_fd, label=label)
        os.replace(src, dst, src_dir_fd=src_fd, dst_dir_fd=dst_fd)
    else:
        os.unlink(src, dir_fd=src_fd)


def atomic_write(path, write, *, overwrite: bool = False, mode: str = "w") -> Path:
    """Write a file through ``write(fileobj)`` into a temporary file, then rename it into place.

    Raises
    ------
    InvalidInputError
        If ``path`` exists and ``overwrite`` is false, if it is anything but a regular file, or if
        the file cannot be written (a full disk, a name too long, no permission): then nothing
        is left behind.
    """
    path = as_path(path)
    check_replaceable(path, overwrite=overwrite)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name[:40]}.", suffix=".part")
    except OSError as exc:
        raise os_error(exc, "write to", path.parent) from None
    try:
        with os.fdopen(fd, mode, **({"newline": "", "encoding": "utf-8"} if "b" not in mode else {})) as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())  # the data is on disk before the rename makes it visible
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the user's usual mode
        _place(tmp, str(path), overwrite=overwrite, label=path)
    except OSError as exc:  # a full disk, a folder removed meanwhile, ...
        Path(tmp).unlink(missing_ok=True)
        raise os_error(exc, "write", path) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


class folder_lock:  # noqa: N801 - used as a function: ``with folder_lock(path):``
    """Hold the exclusive ``flock`` of the folder ``path`` (which must exist) while in the block.

    Raises
    ------
    InvalidInputError
        If another process (or another ``folder_lock`` of this one) holds it: "... is in use by
        another tractive run".
    """

    def __init__(self, path, what: str = "tractive run"):
        self.path, self.what, self.fd = Path(path), what, None

    def __enter__(self) -> int | None:
        try:
            self.fd = os.open(self.path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0))
        except OSError as exc:
            raise os_error(exc, "open output folder", self.path) from None
        if fcntl is not None:
            try:
                fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(self.fd)
                self.fd = None
                raise InvalidInputError(f"{describe_path(self.path)} is in use by another {self.what} (its folder "
                                        "is locked); wait for that run to finish or choose another folder") from None
            except OSError:  # a file system without flock: go on unlocked
                pass
        return self.fd

    def __exit__(self, *exc) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing the descriptor releases the lock
            self.fd = None


class output_set:  # noqa: N801 - used as a function: ``with output_set(out, names) as stage:``
    """Write a set of files into ``out_dir`` as one transaction (see the module's description).

    ``with output_set(out, names, overwrite=...) as stage:`` checks ``names`` (none there unless
    ``overwrite``, none anything but a regular file, none one of ``inputs``), locks the folder and
    gives the staging folder ``stage``; write every file into ``stage / name``. When the block ends
    without an error the files move into ``out``; after an error nothing of them remains.
    """

    def __init__(self, out_dir, names, *, overwrite: bool = False, inputs=()):
        self.out, self.names, self.inputs = as_path(out_dir, "output folder"), list(names), list(inputs)
        self.overwrite = check_flag("overwrite", overwrite)
        self.created = self.locked = False
        self.stage: Path | None = None
        self.lock = None

    def __enter__(self) -> Path:
        out = self.out
        _check_folder(out)
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            try:
                os.mkdir(out)
                self.created = True
            except FileExistsError:
                pass
        except OSError as exc:
            raise os_error(exc, "create output folder", out) from None
        try:
            self._enter()
        except BaseException:
            self._clean(remove_out=self.created and self.locked)
            raise
        return self.stage

    def _enter(self) -> None:
        out = self.out
        self.lock = folder_lock(out)
        fd = self.lock.__enter__()
        self.locked = True
        if not os.access(out, os.W_OK | os.X_OK):
            raise InvalidInputError(f"output folder {describe_path(out)} is not writable")
        existing = [n for n in self.names if check_replaceable(n, overwrite=True, dir_fd=fd, label=out / n)]
        if existing and not self.overwrite:
            raise InvalidInputError(f"{describe_path(out)} already holds {', '.join(existing)}; choose another folder "
                                    "or pass --force (overwrite=True) to replace them")
        check_not_inputs([out / n for n in existing], self.inputs)
        for entry in os.scandir(out):  # staging folders of a run that was killed (the lock says none is running)
            if entry.name.startswith("." + _STAGING) and entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path, ignore_errors=True)
        where = out.parent if self.created else out
        prefix = f".{out.name[:40]}.{_STAGING}" if self.created else f".{_STAGING}"
        try:
            self.stage = Path(tempfile.mkdtemp(dir=where, prefix=prefix))
        except OSError as exc:
            raise os_error(exc, "write to", where) from None

    def __exit__(self, exc_type, exc, tb) -> bool:
        committed = False
        try:
            if exc_type is None:
                self._commit()
                committed = True
        except OSError as err:
            raise os_error(err, "write the results into", self.out) from None
        finally:
            self._clean(remove_out=self.created and not committed)
        if isinstance(exc, OSError):  # a full disk while writing: one line, and nothing was written
            raise os_error(exc, "write the results into", self.out) from None
        return False

    def _commit(self) -> None:
        stage, out = self.stage, self.out
        if self.created:
            os.chmod(stage, 0o777 & ~_umask())
            try:
                os.rename(stage, out)  # onto the empty folder this run made: the whole set appears at once
            except OSError:  # something was put into it meanwhile: file by file as below
                pass
            else:
                self.stage = None
                return
        names = sorted(os.listdir(stage))
        placed = []
        sfd = os.open(stage, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        dfd = self.lock.fd if self.lock.fd is not None else None
        try:
            for name in names:  # check every name before moving any
                check_replaceable(name, overwrite=self.overwrite, dir_fd=dfd, label=out / name)
            for name in names:
                _place(name, name if dfd is not None else str(out / name), overwrite=self.overwrite, src_fd=sfd,
                       dst_fd=dfd, label=out / name)
                placed.append(name)
        except BaseException:
            if not self.overwrite:  # the new files this run placed: take them back out
                for name in placed:
                    try:
                        os.unlink(name if dfd is not None else out / name, dir_fd=dfd)
                    except OSError:
                        pass
            raise
        finally:
            os.close(sfd)

    def _clean(self, *, remove_out: bool) -> None:
        if self.stage is not None:
            shutil.rmtree(self.stage, ignore_errors=True)
            self.stage = None
        if self.lock is not None:
            self.lock.__exit__()
            self.lock = None
        if remove_out:
            try:
                os.rmdir(self.out)  # only if still empty
            except OSError:
                pass


def _read_umask() -> int:
    """The process's umask, read without changing it where the system allows (Linux), else by
    setting and restoring it once, at import, before any thread of the package runs."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _read_umask()


def _umask() -> int:
    return _UMASK


def jsonable(value: Any, where: str = "") -> Any:
    """``value`` with numpy numbers as Python ones; a NaN or infinity anywhere is refused, naming its key."""
    if isinstance(value, dict):
        return {str(k): jsonable(v, f"{where}.{k}" if where else str(k)) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        v = float(value)
        if not math.isfinite(v):
            at = f" at {where}" if where else ""
            raise InvalidInputError(f"refusing to write a non-finite number ({v}){at} to JSON: the inputs are beyond "
                                    "what the model can represent")
        return v
    return value


def check_finite_table(frame, label: str, *, empty_columns_ok: bool = False) -> None:
    """Refuse a table (a DataFrame) with a NaN or infinity in a float column, naming column and row.

    ``empty_columns_ok``: a column that is NaN in every row (the temperature of a thermal model the
    vehicle lacks) is no number at all and is let through (CSV writes it as empty cells)."""
    for name, column in frame.items():
        values = np.asarray(column)
        if values.dtype.kind != "f":
            continue
        bad = ~np.isfinite(values)
        if empty_columns_ok and values.size and np.isnan(values).all():
            continue
        if bad.any():
            i = int(np.argmax(bad))
            raise InvalidInputError(f"refusing to write {label}: {name} is not finite at row {i} ({values[i]}); the "
                                    "inputs are beyond what the model can represent")


def write_json(data: dict, path, *, overwrite: bool = False) -> Path:
    """Write a mapping as indented JSON, atomically (a NaN or infinity is refused)."""
    text = json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n"
    return atomic_write(path, lambda fh: fh.write(text), overwrite=overwrite)
