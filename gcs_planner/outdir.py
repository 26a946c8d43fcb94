"""Output folders that never lose a user's files and are old-whole or new-whole.

Every folder this tool writes (``plan -o``, a batch job, ``fly -o``) carries a
completeness marker, :data:`MARKER`, written last. A folder is published in one of two
ways:

- **swap** (the folder is absent or one of ours): everything is written into a
  temporary sibling, the marker last, and the sibling replaces the folder by rename
  (``renameat2(RENAME_EXCHANGE)`` where Linux has it, so the path never disappears).
  Files a user added to one of our folders are carried over, never deleted.
- **in place** (the folder cannot be renamed, e.g. ``-o .``, or it is a user's non-empty
  folder and ``--force`` was given): the marker is first rewritten as incomplete, each
  of our files is renamed in (each atomically), stale files that *we* wrote before are
  removed, and the marker is written complete last. Nothing else is touched.

Readers call :func:`check_complete`: a folder whose marker says incomplete (an
interrupted in-place write) is refused. A folder without a marker (made by hand or by
an older version) is read as it is.

A lock file beside the folder, held with ``flock`` and naming the holder's pid, keeps
two writers apart; the second gets a one-line error naming the first.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import hashlib
import json
import os
import re
import shutil
import stat
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from gcs_planner import interrupts
from gcs_planner.errors import ConfigError, GcsPlannerError
from gcs_planner.fileio import make_temp_dir, write_atomic
from gcs_planner.input_file import read_input_bytes, read_input_json

#: completeness marker written last into every output folder
MARKER = ".gcs-planner.json"
_RENAME_EXCHANGE = 2


class OutputError(GcsPlannerError):
    """The output folder cannot be used (not ours, locked, incomplete): exit 2."""

    exit_code = 2


@dataclass(frozen=True)
class FolderState:
    """What an existing path holds, as far as publishing is concerned."""

    exists: bool
    ours: bool  #: holds our marker
    empty: bool
    files: tuple[str, ...] = ()  #: the files our marker lists (relative paths)
    complete: bool = True


def read_marker(folder: Path) -> dict | None:
    """The marker's content, or None when there is none (or it is unreadable).

    A marker is input like any other file (a user or another tool may have written it):
    read through the input guard (a FIFO, a 10 GB or a 10 000-deep file is "no marker"),
    and its ``files`` are trusted only inside ``folder`` (:func:`_our_files`)."""
    try:
        data = read_input_json(folder / MARKER, lambda reason: ValueError(reason))
    except (ValueError, ConfigError):
        return None
    return data if isinstance(data, dict) else None


def _our_files(folder: Path, listed: object) -> tuple[str, ...]:
    """The marker's ``files`` that name a file inside ``folder``: relative, no ``..``, no
    symlinked folder on the way out. A marker naming ``../v/p.txt`` or ``/etc/x`` made
    ``plan -o .`` delete that file."""
    if not isinstance(listed, list):
        return ()
    root = os.path.realpath(folder)
    out = []
    for rel in listed:
        if not isinstance(rel, str) or not rel or "\0" in rel or os.path.isabs(rel):
            continue
        parts = Path(rel).parts
        if ".." in parts or rel != os.path.normpath(rel):
            continue
        parent = os.path.realpath(os.path.join(root, os.path.dirname(rel)))
        if parent != root and not parent.startswith(root + os.sep):
            continue  # through a symlink to elsewhere
        out.append(rel)
    return tuple(out)


def folder_state(folder: Path) -> FolderState:
    """Whether ``folder`` exists, is ours, is empty, and which files we wrote."""
    if not folder.exists():
        return FolderState(False, False, True)
    if not folder.is_dir():
        raise OutputError(f"{folder}: exists and is not a folder")
    marker = read_marker(folder)
    empty = not any(folder.iterdir())
    if marker is None or marker.get("tool") != "gcs-planner":
        return FolderState(True, False, empty)
    files = _our_files(folder, marker.get("files", []))
    return FolderState(True, True, empty, files, bool(marker.get("complete")))


def check_complete(folder: str | os.PathLike[str]) -> None:
    """Refuse a folder whose marker says an in-place write was interrupted."""
    path = Path(folder)
    marker = read_marker(path) if path.is_dir() else None
    if marker is not None and marker.get("tool") == "gcs-planner" and not marker.get("complete"):
        raise OutputError(f"{path}: incomplete output (a write into it was interrupted); "
                          "write it again")


def check_writable(folder: Path, *, force: bool = False) -> FolderState:
    """Refuse a non-empty folder that is not one of our outputs, unless ``force``."""
    state = folder_state(folder)
    if state.exists and not state.ours and not state.empty and not force:
        raise OutputError(
            f"{folder}: folder is not empty and is not a gcs-planner output (no {MARKER}); "
            "choose an empty or new folder, or pass --force to add our files to it "
            "(nothing else in it is touched)")
    return state


# --- the lock -----------------------------------------------------------------------

def lock_path(folder: Path) -> Path:
    """The lock file of ``folder``: a hidden sibling (the folder itself gets swapped)."""
    full = Path(os.path.abspath(folder))
    return full.parent / f".{full.name or 'root'}.gcs-lock"


@contextlib.contextmanager
def folder_lock(folder: Path) -> Iterator[Path]:
    """Hold the folder's writer lock; OutputError naming the holder's pid if taken."""
    path = lock_path(folder)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{folder}: cannot create the folder's parent: {exc.strerror or exc}") from None
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise OutputError(f"{path}: cannot create the lock file: {exc.strerror or exc}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _read_pid(fd)
            os.close(fd)
            who = f"pid {holder}" if holder else "another process"
            raise OutputError(f"{folder}: another gcs-planner ({who}) is writing this folder "
                              f"(lock {path}); wait for it or choose another folder") from None
        # The holder before us may have unlinked the file after we opened it: retry on
        # the path's current file, or two writers would hold locks on different inodes.
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield path
    finally:
        with contextlib.suppress(OSError):
            path.unlink()
        os.close(fd)


def _read_pid(fd: int) -> int | None:
    try:
        return int(os.pread(fd, 32, 0).decode().strip() or 0) or None
    except (OSError, ValueError):
        return None


# --- publishing ---------------------------------------------------------------------

def _stage_names(name: str) -> re.Pattern[str]:
    """The staging and old-copy folders of a folder ``name`` (tempfile's 8-character suffix)."""
    return re.compile(rf"^\.{re.escape(name)}\.(?:tmp|old)-[A-Za-z0-9_]{{8}}$")


def remove_stale_stages(final: Path) -> list[Path]:
    """Remove what a killed publish of ``final`` left: ``.NAME.tmp-*`` / ``.NAME.old-*``
    beside it and ``.gcs-stage-*`` inside it. Call with ``final``'s lock held: then no
    other run is using them. Returns what was removed."""
    pattern, found = _stage_names(final.name), []
    with contextlib.suppress(OSError):
        found += [p for p in final.parent.iterdir() if pattern.match(p.name)]
    with contextlib.suppress(OSError):
        found += [p for p in final.iterdir() if re.fullmatch(r"\.gcs-stage-[A-Za-z0-9_]{8}", p.name)]
    removed = []
    for p in found:
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


def _can_rename(folder: Path) -> bool:
    """False for the working folder, its ancestors and mount points (rename fails EBUSY)."""
    full = Path(os.path.realpath(folder))
    cwd = Path(os.path.realpath(os.getcwd()))
    if full == cwd or full in cwd.parents or full.parent == full:
        return False
    return not (full.exists() and os.path.ismount(full))


def _exchange(a: Path, b: Path) -> bool:
    """Atomically exchange two paths (Linux renameat2); False when unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd = -100
    rc = fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _listing(folder: Path) -> list[str]:
    """Every file under ``folder`` (relative, sorted), the marker excluded."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                  if p.is_file() and p.name != MARKER)


def write_marker(folder: Path, kind: str, files: list[str], complete: bool) -> None:
    """Write ``folder``'s marker (atomically, flushed): ours, of ``kind``, listing ``files``."""
    doc = {"tool": "gcs-planner", "kind": kind, "complete": complete, "files": files}
    write_atomic(folder / MARKER, json.dumps(doc, indent=1) + "\n", fsync=True)


def _carry_user_files(old: Path, ours: tuple[str, ...], new: Path) -> None:
    """Copy into ``new`` the top-level entries of ``old`` that we did not write."""
    top_ours = {f.split("/", 1)[0] for f in ours} | {MARKER}
    for entry in old.iterdir():
        if (entry.name in top_ours or entry.name.startswith(".gcs-stage-")
                or (new / entry.name).exists()):
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.copytree(entry, new / entry.name, symlinks=True)
        else:
            shutil.copy2(entry, new / entry.name, follow_symlinks=False)


def _publish_swap(stage: Path, final: Path, kind: str, state: FolderState) -> None:
    write_marker(stage, kind, _listing(stage), True)
    if state.exists:
        _carry_user_files(final, state.files, stage)
    with interrupts.held():
        if state.exists and _exchange(stage, final):
            pass  # stage now holds the old folder
        elif state.exists:
            old = Path(tempfile.mkdtemp(prefix=f".{final.name}.old-", dir=final.parent))
            os.replace(final, old / final.name)
            os.replace(stage, final)
            stage = old
        else:
            os.replace(stage, final)
            return
    shutil.rmtree(stage, ignore_errors=True)


def _publish_in_place(stage: Path, final: Path, kind: str, state: FolderState) -> None:
    new_files = _listing(stage)
    with interrupts.held():
        write_marker(final, kind, sorted(set(new_files) | set(state.files)), False)
    root = os.path.realpath(final)
    for rel in new_files:
        target = final / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        parent = os.path.realpath(target.parent)
        if parent != root and not parent.startswith(root + os.sep):  # a symlinked sub-folder
            raise OutputError(f"{target.parent}: leads out of {final} (a symlink); cannot write "
                              "our file through it")
        if target.is_dir() and not target.is_symlink():
            raise OutputError(f"{target}: is a folder; cannot write our file over it")
        os.replace(stage / rel, target)
    for rel in set(state.files) - set(new_files):  # stale files of our own earlier run only
        with contextlib.suppress(OSError):
            (final / rel).unlink()
    write_marker(final, kind, new_files, True)


@contextlib.contextmanager
def output_folder(folder: str | os.PathLike[str], kind: str, *, force: bool = False,
                  lock: bool = True) -> Iterator[Path]:
    """Yield an empty staging folder; on success publish it as ``folder`` (see module doc).

    On any exception (an interrupt too) the staging folder is removed and ``folder`` is
    left as it was. ``kind`` ("plan", "batch-job", "flight") is recorded in the marker.
    """
    final = Path(os.path.abspath(folder))
    state = check_writable(final, force=force)
    with folder_lock(final) if lock else contextlib.nullcontext():
        remove_stale_stages(final)  # a SIGKILLed run's, never cleaned before (4.9 MB each)
        in_place = state.exists and (not state.ours or not _can_rename(final))
        stage: Path | None = None
        try:
            # a signal between creating the folder and the try would leak it: hold them
            # until the finally below is armed (they are delivered right after)
            with interrupts.held():
                try:
                    stage = (Path(tempfile.mkdtemp(prefix=".gcs-stage-", dir=final)) if in_place
                             else make_temp_dir(final))
                except OSError as exc:
                    raise OutputError(f"{final}: cannot write here: {exc.strerror or exc}") from None
            yield stage
            state = folder_state(final)  # re-read under the lock
            if in_place:
                _publish_in_place(stage, final, kind, state)
            else:
                _publish_swap(stage, final, kind, state)
        except OSError as exc:
            raise OutputError(f"{final}: cannot write: {exc.strerror or exc}") from None
        finally:
            if stage is not None:
                with interrupts.held():  # a second Ctrl-C must not stop the clean-up
                    shutil.rmtree(stage, ignore_errors=True)


@contextlib.contextmanager
def written_in_place(folder: str | os.PathLike[str], kind: str) -> Iterator[Path]:
    """For outputs that grow while they are written (a flight's tlog): lock the folder,
    mark it incomplete, yield it, and mark it complete when the block ends normally.

    A killed run leaves the marker incomplete, and readers say so.
    """
    final = Path(os.path.abspath(folder))
    state = check_writable(final)
    with folder_lock(final):
        before = _snapshot(final) if state.exists else {}
        try:
            old_marker = (final / MARKER).read_bytes() if state.ours else None
            final.mkdir(parents=True, exist_ok=True)
            write_marker(final, kind, list(state.files), False)
        except OSError as exc:
            raise OutputError(f"{final}: cannot write: {exc.strerror or exc}") from None
        try:
            yield final
        except BaseException:
            if _snapshot(final) == before:  # refused before writing anything: leave it as it was
                _undo_marker(final, state.exists, old_marker)
            raise
        write_marker(final, kind, _listing(final), True)


def _snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file but the marker: relative path -> (size, mtime ns)."""
    out = {}
    for p in folder.rglob("*"):
        if p.name != MARKER and p.is_file():
            st = p.stat()
            out[str(p.relative_to(folder))] = (st.st_size, st.st_mtime_ns)
    return out


def _undo_marker(folder: Path, existed: bool, old_marker: bytes | None) -> None:
    """Put back the marker a failed in-place write found (a bad mission or a refused
    connection left an empty folder marked incomplete, or marked a whole earlier flight
    incomplete, which readers then refused)."""
    with contextlib.suppress(OSError):
        if old_marker is not None:
            write_atomic(folder / MARKER, old_marker, fsync=True)
            return
        (folder / MARKER).unlink()
        if not existed:
            folder.rmdir()  # fails, and stays, if anything else is in it


# --- single output files -----------------------------------------------------------

#: the mark our HTML pages carry in their <head> (report/html.py writes it)
HTML_GENERATOR = '<meta name="generator" content="gcs-planner">'
#: the PNG text chunk our figures carry (matplotlib ``metadata={"Software": ...}``)
PNG_SOFTWARE = "gcs-planner"
#: the first line of a site file ``import`` wrote: the SHA-256 of the rest of the file
IMPORT_HEADER = "# gcs-planner import sha256:"


def import_header(body: str) -> str:
    """The line that makes ``body`` (an imported site YAML) recognisably ours, unedited."""
    return f"{IMPORT_HEADER}{hashlib.sha256(body.encode('utf-8')).hexdigest()}\n"


def is_our_file(path: Path) -> bool:
    """True if the regular file ``path`` is one we wrote and nobody edited since.

    By content, per kind: HTML with our generator mark, PNG with our Software text,
    ``.plan`` with our ``gcsPlanner`` block, a scene export whose ``.json`` sidecar is
    ours, an imported site whose first line is the SHA-256 of the rest. A ``.waypoints``
    file (no room for a mark) or anything else is never ours: --force replaces it.
    """
    suffix = path.suffix.lower()
    try:
        if suffix in (".glb", ".stl"):
            side = read_input_json(path.with_name(path.name + ".json"), lambda r: ValueError(r))
            return isinstance(side, dict) and isinstance(side.get("frame"), dict) \
                and "gltf_root" in side["frame"]
        data = read_input_bytes(path, lambda r: ValueError(r))
    except (ValueError, ConfigError):
        return False
    head = data[:65536]
    if suffix in (".html", ".htm"):
        return HTML_GENERATOR.encode() in head
    if suffix == ".png":
        return b"\x89PNG" == head[:4] and PNG_SOFTWARE.encode() in head
    if suffix == ".plan":
        return b'"gcsPlanner"' in data and b'"fileType": "Plan"' in head
    if suffix in (".yaml", ".yml"):
        text = data.decode("utf-8", "replace")
        first, _, body = text.partition("\n")
        return first.startswith(IMPORT_HEADER) and first + "\n" == import_header(body)
    return False


def check_output_file(path: str | os.PathLike[str], option: str, *, force: bool = False,
                      inputs: tuple[str | os.PathLike[str], ...] = ()) -> Path:
    """Refuse to write ``path`` when it would replace what is not ours.

    Never a device, FIFO, socket or folder (``report -o /dev/null`` replaced the device
    with a regular file), never one of the command's ``inputs`` (``import ledger.csv -o
    ledger.csv``), and an existing file only if :func:`is_our_file` or ``force``.
    Raises OutputError (exit 2) naming the file and the option.
    """
    target = Path(path)
    for given in inputs:
        with contextlib.suppress(OSError):
            if os.path.samefile(given, target):
                raise OutputError(f"{target}: {option} is the input file {given}; choose another "
                                  "output file")
    try:
        st = os.stat(target)
    except (FileNotFoundError, NotADirectoryError):  # the parent's creation says why
        return target
    except OSError as exc:
        raise OutputError(f"{target}: {option}: cannot check it: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "a device, FIFO or socket"
        raise OutputError(f"{target}: {option} is {kind}, expected a file name to write (never replaced)")
    if not force and not is_our_file(target):
        raise OutputError(f"{target}: {option}: exists and is not a file gcs-planner wrote (or it was "
                          "edited since); choose another name, or pass --force to replace it")
    return target


def check_job_name(src: str, key: str, name: object) -> str:
    """A batch job's name is one path component: no ``.``, ``..``, separators or empties."""
    if (not isinstance(name, str) or name.strip(" .") == "" or "/" in name or "\\" in name
            or "\0" in name or name.startswith(".")):
        raise ConfigError(src, key, f"expected a folder name (letters, digits, . _ -, not starting "
                                    f"with '.'), got {name!r}")
    return name
