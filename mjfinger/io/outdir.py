"""Results folders that lose nothing: claimed at the start, written aside, moved into place.

The rules, for every folder mjfinger writes (a run, a batch):

- ``--out`` is never the working directory, one of its parents, the home folder or
  the file-system root, and never a folder that holds one of the run's input files.
- An existing, non-empty ``--out`` is replaced only with ``--force``, only when
  mjfinger wrote it (it holds the marker file ``.mjfinger``), only by a folder of the
  same kind (a run never replaces a batch, nor a batch a run), and only when it holds
  nothing mjfinger did not write: the marker keeps the manifest of every file mjfinger
  put there (``files``, updated by replay, render and export), and a folder holding
  anything else is refused with its name. A run never deletes anything it did not create.
- The folder is claimed at the start with a lock file beside it (``.NAME.lock``,
  hard-linked into place with this process's PID already in it, so it exists only
  complete), so a second run into the same ``--out`` fails at once.
- Results are written into a hidden ``.NAME.incomplete-PID-XXXX`` folder beside
  ``--out`` and moved into place when complete; such folders left by killed runs
  (their process gone) are removed by the next run into the same place.
- A folder that appeared at ``--out`` while the run worked is left alone: the run
  keeps its results under a visible name and says so.

Files written into an existing run folder (replay, render) go through
:func:`write_file_atomic`, which never follows a symlink.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from mjfinger import __version__
from mjfinger.core.errors import UserError

MAX_NAME_BYTES = 200  # the longest results folder name (NAME_MAX 255 less the working folder's additions)
MARKER = ".mjfinger"
"""Marker file of a folder written by mjfinger: JSON {"kind", "mjfinger_version", "files"
(the manifest of a run or capability folder)}."""


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def written_by_mjfinger(folder: Path) -> bool:
    """Whether `folder` holds mjfinger's marker file (MARKER), a plain file and not a link."""
    return (Path(folder) / MARKER).is_file() and not (Path(folder) / MARKER).is_symlink()


def read_marker(folder: Path) -> dict | None:
    """The marker of a folder mjfinger wrote ({"kind", "mjfinger_version", "files"}), or
    None when there is none or it is not mjfinger's (unreadable, a link, not an object)."""
    if not written_by_mjfinger(folder):
        return None
    try:
        data = json.loads((Path(folder) / MARKER).read_text())
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    return data if isinstance(data, dict) else None


def manifest(folder: Path) -> list[str]:
    """Every file below `folder` (relative POSIX paths, links as files, the marker left
    out), sorted: what a manifest is compared with."""
    folder = Path(folder)
    out = []
    for p in sorted(folder.rglob("*")):
        if p.name == MARKER and p.parent == folder:
            continue
        if p.is_symlink() or not p.is_dir():
            out.append(p.relative_to(folder).as_posix())
        elif not any(p.iterdir()):
            out.append(p.relative_to(folder).as_posix() + "/")  # an empty folder mjfinger did not list
    return out


def marker_text(kind: str, files: Iterable[str]) -> str:
    """The marker's content: what kind of folder, by which mjfinger, and its manifest."""
    return json.dumps({"kind": kind, "mjfinger_version": __version__, "files": sorted(set(files))}) + "\n"


def write_marker(folder: Path, kind: str, files: Iterable[str] | None = None) -> None:
    """The marker with its manifest: `files`, or every file now in `folder`."""
    write_file_atomic(Path(folder) / MARKER, marker_text(kind, manifest(folder) if files is None else files),
                      _record=False)


def _manifest_holder(path: Path) -> tuple[Path, dict] | None:
    """The mjfinger folder whose manifest covers `path` (up to three levels up:
    run/opensim/id_results/x.sto) and its marker, or None."""
    for folder in list(path.parents)[:3]:
        marker = read_marker(folder)
        if marker is not None and isinstance(marker.get("files"), list):
            return folder, marker
    return None


def record_written(path: Path) -> None:
    """Add `path`, just written by mjfinger, to the manifest of the mjfinger folder that
    holds it (_manifest_holder), if any."""
    path = Path(path)
    if (held := _manifest_holder(path)) is not None:
        folder, marker = held
        rel = path.relative_to(folder).as_posix()
        if rel not in marker["files"]:
            write_marker(folder, str(marker.get("kind", "run")), [*marker["files"], rel])


def written_by_us(path: Path) -> bool:
    """Whether the file `path` is listed in the manifest record_written would add it to."""
    path = Path(path)
    held = _manifest_holder(path)
    return held is not None and path.relative_to(held[0]).as_posix() in held[1]["files"]


def refuse_foreign(paths: Iterable[Path | str], what: str, *, way_out: str = "move it away or choose another path") -> None:
    """Before any work: a file that a command would replace must be one mjfinger wrote
    (written_by_us); a user's own file there is never overwritten (UserError naming it)."""
    for path in map(Path, paths):
        if path.is_symlink():
            raise UserError(f"{what}: {path} is a symbolic link; mjfinger does not write through links in a results folder")
        if path.exists() and not written_by_us(path):
            raise UserError(f"{what}: {path} exists and is not a file mjfinger recorded as its own (in a results folder's "
                            f"manifest), so it is not replaced; {way_out}")


def _foreign(out: Path, marker: dict) -> list[str]:
    """What `out` holds that its manifest does not list (mjfinger did not write it)."""
    listed = marker.get("files")
    if not isinstance(listed, list):
        return ["(no manifest: written by an older mjfinger)"]
    listed = set(listed)
    return [f for f in manifest(out) if f not in listed]


def _protected(out: Path) -> str | None:
    """Why `out` (resolved) may never be replaced, or None."""
    cwd = Path.cwd().resolve()
    if out == cwd or out in cwd.parents:
        return "is the working directory or one of its parents"
    if out == Path(out.anchor):
        return "is the root of the file system"
    with contextlib.suppress(RuntimeError, KeyError):
        if out == Path.home().resolve():
            return "is the home folder"
    return None


def check_out_dir(out: Path | str, force: bool, *, inputs: Iterable[Path | str] = (), option: str = "--out",
                  kind: str = "run", probe: bool = True) -> Path:
    """Fail early (before any work) when the folder cannot be used; returns it resolved.
    inputs: files the run reads (experiment, trajectory): `out` may not hold them.
    kind 'batch': a non-empty folder is resumed, so it must be mjfinger's (no --force).
    probe: also make and remove a folder beside it to show it can be written there (the
    claim itself shows it, so claimed_out_dir leaves this out)."""
    given = str(out)
    out = Path(out)
    if out.is_symlink():
        raise UserError(f"{option} {given}: is a symbolic link; give the folder itself")
    out = out.resolve()
    why = _protected(out)
    if why:
        raise UserError(f"{option} {given}: {why}; give a new folder for the results")
    for f in inputs:
        f = Path(f).resolve()
        if f == out or out in f.parents:
            raise UserError(f"{option} {given}: holds the input file {f}; give another folder for the results")
    if len(out.name.encode()) > MAX_NAME_BYTES:  # its hidden working folder beside it adds ~40 characters
        raise UserError(f"{option} {given}: the folder name is {len(out.name.encode())} bytes long; at most "
                        f"{MAX_NAME_BYTES} (file systems allow 255, and mjfinger works beside it under a longer name)")
    if out.exists() and not out.is_dir():
        raise UserError(f"{option} {given}: exists and is not a folder")
    if out.exists() and any(out.iterdir()):
        marker = read_marker(out)
        held = None if marker is None else str(marker.get("kind", "run"))
        if kind == "batch":
            if marker is None:
                raise UserError(f"{option} {given}: not a batch folder mjfinger wrote (no {MARKER} marker); choose "
                                "another folder")
            if held != "batch":
                raise UserError(f"{option} {given}: holds a {held} mjfinger wrote, not a batch; choose another folder")
            return out
        if not force:
            raise UserError(f"{option} {given}: folder exists and is not empty; choose another or pass --force to replace it")
        if marker is None:
            raise UserError(f"{option} {given}: not a folder mjfinger wrote (no {MARKER} marker); --force replaces only "
                            "mjfinger's own results - move it away or choose another folder")
        if held != kind:
            raise UserError(f"{option} {given}: holds a {held} mjfinger wrote; --force replaces a {kind} only with a {kind} "
                            "- choose another folder")
        foreign = _foreign(out, marker)
        if foreign:
            raise UserError(f"{option} {given}: holds {foreign[0]}" + (f" and {len(foreign) - 1} more" if len(foreign) > 1
                            else "") + ", which mjfinger did not write; --force replaces only mjfinger's own results - "
                            "move it away or choose another folder")
    if probe:
        _check_writable(out, f"{option} {given}")
    elif out.is_dir() and not os.access(out, os.W_OK | os.X_OK):
        raise UserError(f"{option} {given}: the folder is read-only; give a folder you can write to")
    return out


def _check_writable(out: Path, what: str) -> None:
    """UserError before any work when the results could not be put at `out`: a read-only
    target folder, or a folder beside which mjfinger cannot make its working folder (a
    read-only or missing parent that cannot be created). The probe leaves nothing."""
    if out.is_dir() and not os.access(out, os.W_OK | os.X_OK):
        raise UserError(f"{what}: the folder is read-only; give a folder you can write to")
    parent = out.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent  # the nearest folder that exists: the missing ones are created there
    try:
        probe = tempfile.mkdtemp(prefix=f".{out.name[:40]}.probe-", dir=parent)
    except OSError as exc:
        raise UserError(f"{what}: cannot write in {parent} ({exc.strerror}); give a folder you can write to") from None
    os.rmdir(probe)


def _clean_stale(out: Path, name: str | None = None) -> None:
    """Remove .NAME.incomplete-PID-* folders beside `out` whose process is gone (NAME:
    out's name, or the glob `name`, e.g. "case*" for a batch's killed cases)."""
    name = out.name if name is None else name
    for p in out.parent.glob(f".{name}.incomplete-*"):
        pid_text = p.name.rsplit(".incomplete-", 1)[1].split("-", 1)[0]
        if p.is_dir() and not p.is_symlink() and pid_text.isdigit() and not _pid_alive(int(pid_text)):
            shutil.rmtree(p, ignore_errors=True)


def clean_stale_cases(batch: Path) -> None:
    """Remove the half-written case folders (.caseNNNN.incomplete-PID-*) of a batch's
    workers that are gone (killed by Ctrl-C or SIGTERM)."""
    _clean_stale(Path(batch) / "case", "case*")
    # ... and the case locks (.caseNNNN.lock, and one still being staged, .caseNNNN.lock-*)
    # whose process is gone: each holds its writer's PID
    for p in list(Path(batch).glob(".case*.lock")) + list(Path(batch).glob(".case*.lock-*")):
        try:
            pid = int(p.read_text().strip() or 0) if p.is_file() and not p.is_symlink() else None
        except (OSError, ValueError):
            pid = 0
        if pid is not None and not _pid_alive(pid):
            p.unlink(missing_ok=True)


def _lock_path(out: Path) -> Path:
    return out.parent / f".{out.name}.lock"


def claim_lock(out: Path, option: str) -> Path:
    """Create .NAME.lock beside `out` for this process (O_EXCL), taking over a lock whose
    process is gone; UserError when a live process holds it. Returns the lock file."""
    lock = _lock_path(out)
    # the lock appears with its PID already in it (written aside, then hard-linked into
    # place, which fails if a lock exists): a competitor never reads an empty lock and
    # takes it for a stale one
    fd, staged = tempfile.mkstemp(prefix=f".{out.name}.lock-", dir=out.parent)
    with os.fdopen(fd, "w") as f:
        f.write(f"{os.getpid()}\n")
    os.chmod(staged, 0o644)
    try:
        return _link_lock(Path(staged), lock, out, option)
    finally:
        os.unlink(staged)


def _link_lock(staged: Path, lock: Path, out: Path, option: str) -> Path:
    for _ in range(2):
        try:
            try:
                os.link(staged, lock)
            except FileExistsError:
                raise
            except OSError:  # a file system without hard links: create, then write at once
                fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
                with os.fdopen(fd, "w") as f:
                    f.write(staged.read_text())
        except FileExistsError:
            try:
                pid = int(lock.read_text().strip() or 0)
            except (OSError, ValueError):
                pid = 0
            if _pid_alive(pid) and pid != os.getpid():
                raise UserError(f"{option} {out}: another mjfinger process (pid {pid}) is writing there; wait for it "
                                f"or choose another folder") from None
            lock.unlink(missing_ok=True)  # stale: its process is gone
            continue
        return lock
    raise UserError(f"{option} {out}: could not claim the folder (lock file {lock})")


@contextlib.contextmanager
def claimed_out_dir(out: Path | str, force: bool, *, kind: str = "run", inputs: Iterable[Path | str] = (),
                    option: str = "--out", in_claimed: bool = False) -> Iterator[Path]:
    """Claim `out`, yield a fresh temporary folder beside it to write into, and move that
    into place when the block ends without an exception (else remove it). No probe folder:
    making the lock and the working folder beside `out` is the test that it can be written.

    in_claimed: `out` lies in a folder this process's command has claimed for itself (a
    batch's case folder: the batch holds its folder's lock, and each case is run by one
    worker). A new `out` then needs no claim of its own: the working folder is renamed into
    place, which fails, leaving `out` as it was, if anything appeared there meanwhile. An `out`
    that exists (a case run again on resume) goes through the whole claim."""
    if in_claimed and not os.path.lexists(out):
        yield from _placed_new(Path(out), kind, option)
        return
    out = check_out_dir(out, force, inputs=inputs, option=option, kind=kind, probe=False)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        lock = claim_lock(out, option)
    except OSError as exc:  # a read-only or missing parent folder
        raise UserError(f"{option} {out}: cannot write there ({exc.strerror})") from None
    try:
        # checked again now that the folder is ours: a run that finished between the
        # first check and the claim has filled it
        check_out_dir(out, force, inputs=inputs, option=option, kind=kind, probe=False)
        existed = out.exists()
        _clean_stale(out)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.incomplete-{os.getpid()}-", dir=out.parent))
        tmp.chmod(0o755)  # mkdtemp makes 0700; results are for people to read
        try:
            (tmp / MARKER).write_text(marker_text(kind, []))
            yield tmp
            write_marker(tmp, kind)  # the manifest: everything the block wrote
            _place(tmp, out, existed, force, option, kind)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    finally:
        lock.unlink(missing_ok=True)


def _placed_new(out: Path, kind: str, option: str) -> Iterator[Path]:
    """claimed_out_dir's working folder for a new `out` inside a claimed folder (in_claimed)."""
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.incomplete-{os.getpid()}-", dir=out.parent))
    except OSError as exc:  # the claimed folder gone or made read-only meanwhile
        raise UserError(f"{option} {out}: cannot write there ({exc.strerror})") from None
    tmp.chmod(0o755)  # mkdtemp makes 0700; results are for people to read
    try:
        yield tmp
        # the folder is this process's alone until it is renamed: its marker written as it is
        (tmp / MARKER).write_text(marker_text(kind, manifest(tmp)))
        try:
            os.rename(tmp, out)  # onto nothing, or an empty folder; never onto one with files
        except OSError as exc:
            raise UserError(f"{option} {out}: something was written there while this case worked ({exc.strerror}); "
                            "it was left alone") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _place(tmp: Path, out: Path, existed: bool, force: bool, option: str, kind: str) -> None:
    """Move the finished `tmp` to `out`, replacing only what the claim allowed."""
    occupied = out.exists() and any(out.iterdir())
    appeared = occupied and not existed  # someone wrote there while the run worked
    marker = read_marker(out) if occupied else None
    replaceable = force and marker is not None and marker.get("kind", "run") == kind and not _foreign(out, marker)
    if out.is_symlink() or appeared or (occupied and not replaceable):
        kept = out.parent / f"{out.name}.mjfinger-{os.getpid()}"
        os.replace(tmp, kept)
        raise UserError(f"{option} {out}: something else was written there while this run worked; it was left alone "
                        f"and the results are in {kept}")
    if out.exists():
        trash = Path(tempfile.mkdtemp(prefix=f".{out.name}.replaced-", dir=out.parent))
        os.replace(out, trash / "old")
        os.replace(tmp, out)
        shutil.rmtree(trash, ignore_errors=True)
    else:
        os.replace(tmp, out)


def write_file_atomic(path: Path | str, data: bytes | str, *, _record: bool = True) -> None:
    """Write a whole file: into a temporary file beside it, then renamed over it
    (atomic_path). A symlink at `path` is refused, never followed (a run folder may be
    someone else's); the file joins the manifest of the mjfinger folder holding it."""
    with atomic_path(path, _record=_record) as tmp:
        tmp.write_bytes(data.encode() if isinstance(data, str) else data)


@contextlib.contextmanager
def atomic_path(path: Path | str, *, _record: bool = True) -> Iterator[Path]:
    """A temporary path beside `path` for a library that writes a file itself
    (matplotlib, ffmpeg), renamed over `path` when the block succeeds, removed if not:
    a killed or failed write never leaves a truncated file that looks valid. A symlink
    at `path` is refused, never followed; the temporary file has a fresh random name
    (mkstemp), so a link planted under a predictable name is never written through.
    The file joins the manifest of the mjfinger folder holding it (record_written)."""
    path = Path(path)
    if path.is_symlink():
        raise UserError(f"{path}: is a symbolic link; mjfinger does not write through links in a results folder")
    if path.exists() and not path.is_file():
        raise UserError(f"{path}: exists and is not a file")
    fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    if _record:
        record_written(path)


def read_json(path: Path | str, what: str = "file", writer: str = "mjfinger run") -> dict:
    """A JSON object from a file, or UserError naming the file (missing, truncated,
    not an object) and the command that writes it."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise UserError(f"{path}: not found; expected a {what} written by `{writer}`") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise UserError(f"{path}: not a readable {what} ({str(exc).splitlines()[0][:100]}); rerun `{writer}`") from None
    if not isinstance(data, dict):
        raise UserError(f"{path}: not a {what} (expected a JSON object)")
    return data
