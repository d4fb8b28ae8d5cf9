"""Where the suite writes: one policy for every `--out`, folder or file.

A folder the suite writes into holds a manifest, MANIFEST, listing each file the suite wrote
there: its size and SHA-256 once written, "writing" from before its first byte until it is
complete (so the files of a run that stopped part-way are still known as the suite's). A folder
is taken (OutputFolder.claim) when it is new or empty, or when everything in it is a file its
manifest lists, unchanged since (same size and digest), and the manifest is of the same kind
(a run, a campaign, a linear model, FMU builds) and the same owner (the scenario, for runs and
campaigns). Anything else is refused with OutputFolderError before anything is written or
removed: a file where a folder is asked for, a non-empty folder without a manifest, a file or
folder the manifest does not list, a listed file changed since. Only files the manifest lists are
ever replaced or removed.

A one-file output (an SSP archive: claim_file) replaces an existing file only when that file says
it is the suite's own (its `recognise` test), never a folder. Small files are written whole
under a temporary name and renamed into place (OutputFolder.atomic), so a reader never sees half
of one; temporaries end in TEMPORARY, which is how a later claim knows a left-over one as ours.
"""
from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

from ..cosim.budget import free_disk, shown

MANIFEST = ".f16sim-manifest.json"
TEMPORARY = ".f16sim-tmp"  # the suffix of every temporary file the suite writes into an output
WRITING = "writing"  # a manifest entry's state from before the file's first byte until it is whole
DISK_FULL = (errno.ENOSPC, errno.EDQUOT)


class OutputFolderError(ValueError):
    """An output path that cannot or must not be written: the message names the path and why."""


class DiskFull(OSError):
    """The disk filled while the suite wrote `path`: the message says how much was written and free."""

    def __init__(self, message: str, path: Path):
        super().__init__(errno.ENOSPC, message, str(path))
        self.message = message

    def __str__(self) -> str:
        return self.message


def is_disk_full(exc: BaseException) -> bool:
    return isinstance(exc, OSError) and exc.errno in DISK_FULL


def disk_full(path: Path, exc: OSError | None = None, needed: float | None = None,
              written: int | None = None) -> DiskFull:
    """The one-line DiskFull for `path`: what of it is on disk (or `written`), the space left,
    what it needed."""
    path = Path(path)
    if written is None:
        try:
            written = path.stat().st_size
        except OSError:
            written = 0
    need = f" of about {shown(needed)}" if needed else ""
    try:
        free = shown(free_disk(path.parent))
    except OSError:  # the file system cannot say: the message must still be made
        free = "an unknown amount"
    return DiskFull(f"disk full writing {path}: {shown(written)} written{need}, {free} free on its file system",
                    path)


def _digest(path: Path) -> str:
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def _shown(name: str) -> str:
    return name if name.isprintable() else repr(name)


@dataclass
class OutputFolder:
    """A folder the suite writes, with the record of what it wrote there (its manifest)."""

    path: Path
    kind: str  # "run", "campaign", "linear model", "FMU build": what the folder is
    owner: str | None = None  # the scenario of a run or a campaign
    files: dict[str, dict] = field(default_factory=dict)  # relative name -> {"size", "sha256"} | WRITING
    created: bool = False  # made by claim: removed again if nothing is written into it

    @classmethod
    def claim(cls, path: Path, kind: str, owner: str | None = None, option: str = "--out",
              ours: Callable[[Path], bool] | None = None) -> "OutputFolder":
        """The folder `path`, checked (module docstring) and created if it is new; OutputFolderError
        if it must not be written. `ours(file)`: files that say themselves they are the suite's
        (a built FMU's own build record), taken like listed ones."""
        path = Path(path)
        where = f"{option} {path}"
        if path.exists() and not path.is_dir():
            raise OutputFolderError(f"{where}: is a file, not a folder; a {kind} is written into a "
                                    f"folder: choose a new or empty folder")
        created = not path.exists()
        listed: dict[str, dict] = {}
        if not created:
            entries = _entries(path)
            manifest = _read_manifest(path) if MANIFEST in entries else None
            if MANIFEST in entries and manifest is None:
                raise OutputFolderError(f"{where}: its {MANIFEST} is not one f16sim wrote (unreadable); "
                                        f"choose a new or empty folder")
            if manifest is not None and (manifest["kind"] != kind or manifest["owner"] != owner):
                what = manifest["kind"] + (f" of scenario {manifest['owner']!r}" if manifest["owner"] else "")
                mine = kind + (f" of the same scenario ({owner!r})" if owner else "")
                raise OutputFolderError(f"{where}: holds a {what} f16sim wrote; it replaces only a previous "
                                        f"{mine}: choose a new or empty folder")
            listed = manifest["files"] if manifest else {}
            foreign, changed = [], []
            for name, is_file in entries.items():
                if (name == MANIFEST or any(part.endswith(TEMPORARY) for part in name.split("/"))
                        or not is_file and _holds_listed(name, listed)):
                    continue
                if name in listed and is_file:
                    entry = listed[name]
                    if entry != WRITING and not _unchanged(path / name, entry):
                        changed.append(name)
                elif not (is_file and ours is not None and ours(path / name)):
                    foreign.append(name)
            if foreign:
                shown = ", ".join(map(_shown, foreign[:3]))
                shown += f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
                lead = f"not a {kind} folder f16sim wrote" if manifest is None else f"a {kind} folder"
                raise OutputFolderError(f"{where}: not empty and {lead}: holds {shown}, which f16sim did not "
                                        f"write (only files its {MANIFEST} lists are ever replaced): choose a "
                                        f"new or empty folder")
            if changed:
                raise OutputFolderError(f"{where}: {_shown(changed[0])} changed since f16sim wrote it "
                                        f"(size or SHA-256 differ from its {MANIFEST}); it is not replaced: "
                                        f"choose a new or empty folder, or move it")
        try:
            path.mkdir(parents=True, exist_ok=True)
            if not os.access(path, os.W_OK | os.X_OK):
                raise PermissionError(errno.EACCES, "Permission denied")
        except OSError as exc:
            raise OutputFolderError(f"{where}: cannot create or write the folder: {exc.strerror or exc}") from None
        return cls(path, kind, owner, {n: e for n, e in listed.items() if (path / n).exists()}, created)

    def clear(self) -> None:
        """Remove every file the manifest lists (a previous output: nothing old stays beside the new)."""
        for name in sorted(self.files, reverse=True):
            (self.path / name).unlink(missing_ok=True)
            parent = (self.path / name).parent
            while parent != self.path and not any(parent.iterdir()):
                parent.rmdir()
                parent = parent.parent
        # Temporaries left by a process killed mid-write (their names say they are the suite's);
        # links are removed, never followed.
        for name, is_file in sorted(_entries(self.path).items()):
            if name.split("/")[-1].endswith(TEMPORARY) and (self.path / name).parent.exists():
                leftover = self.path / name
                if leftover.is_dir() and not leftover.is_symlink():
                    shutil.rmtree(leftover, ignore_errors=True)
                else:
                    leftover.unlink(missing_ok=True)
        self.files = {}
        self.save()

    def discard(self) -> None:
        """Nothing was written: remove the manifest, and the folder if claim made it and it is empty."""
        if not self.files:
            (self.path / MANIFEST).unlink(missing_ok=True)
            if self.created and self.path.is_dir() and not any(self.path.iterdir()):
                self.path.rmdir()

    def begin(self, name: str) -> Path:
        """Note `name` in the manifest as being written (before its first byte); return its path."""
        target = self._target(name)
        target.parent.mkdir(parents=True, exist_ok=True)
        self.files[name] = WRITING
        self.save()
        return target

    def done(self, *names: str) -> None:
        """Record the size and SHA-256 of files now complete."""
        for name in names:
            target = self.path / name
            self.files[name] = {"size": target.stat().st_size, "sha256": _digest(target)}
        self.save()

    def forget(self, name: str) -> None:
        """A file the suite wrote and then removed (a journal replaced by the final table)."""
        (self.path / name).unlink(missing_ok=True)
        self.files.pop(name, None)
        self.save()

    @contextmanager
    def atomic(self, name: str) -> Iterator[Path]:
        """A temporary path to write `name` to; renamed into place (and recorded) when the block
        ends without an exception, removed otherwise."""
        target = self.begin(name) if name not in self.files else self._target(name)
        staged = target.with_name(f".{target.name}.{os.getpid()}{TEMPORARY}")
        try:
            yield staged
            os.replace(staged, target)
        except BaseException as exc:
            written = staged.stat().st_size if staged.exists() else 0
            staged.unlink(missing_ok=True)
            if not target.exists():
                self.files.pop(name, None)
            if is_disk_full(exc) and not isinstance(exc, DiskFull):
                raise disk_full(target, written=written) from None
            raise
        self.done(name)

    def write_text(self, name: str, text: str, reserve: int = 0) -> Path:
        """`name` written whole (write_reserving), and recorded."""
        if name not in self.files:
            self.begin(name)
        try:
            write_reserving(self._target(name), text, reserve)
        except OSError as exc:
            if is_disk_full(exc):
                raise disk_full(self._target(name), needed=len(text) + reserve, written=0) from None
            raise
        self.done(name)
        return self.path / name

    def save(self) -> None:
        """The manifest, written whole, with room to be rewritten in place on a full disk."""
        record = {"written_by": "f16sim", "kind": self.kind, "owner": self.owner,
                  "files": dict(sorted(self.files.items()))}
        write_reserving(self.path / MANIFEST, json.dumps(record, indent=1), MANIFEST_RESERVE)

    def _move_in(self, staging: Path, names: list[str]) -> list[Path]:
        """Files from `staging` moved into the folder under their names, and recorded."""
        for name in names:
            target = self.path / name
            if (target.exists() or target.is_symlink()) and not (
                    name in self.files and (self.files[name] == WRITING or _unchanged(target, self.files[name]))):
                raise OutputFolderError(f"{target}: exists and f16sim did not write it (its {MANIFEST} "
                                        f"does not list it); it is not replaced: move it first")
        for name in names:
            self.begin(name)
            os.replace(staging / name, self.path / name)
            self.done(name)
        return [self.path / name for name in names]

    @classmethod
    def existing(cls, path: Path, kind: str, owner: str | None = None) -> "OutputFolder":
        """A folder already written (a run folder to draw plots into), with what its manifest
        lists (without one: nothing, of `kind` and `owner`): files are added, and replaced only
        if listed."""
        path = Path(path)
        manifest = _read_manifest(path)
        if manifest is None:
            return cls(path, kind, owner)
        files = {n: e for n, e in manifest["files"].items() if (path / n).exists()}
        return cls(path, manifest["kind"], manifest["owner"], files)

    def _target(self, name: str) -> Path:
        parts = Path(name).parts
        if not parts or Path(name).is_absolute() or any(p in ("", ".", "..") for p in parts) or name == MANIFEST:
            raise ValueError(f"{name!r}: not a file name inside the output folder")
        return self.path / name


MANIFEST_RESERVE = 4096  # bytes: room for the entries of a few files recorded after the disk filled


def write_reserving(path: Path, text: str, reserve: int = 0) -> None:
    """`text` written to `path` whole: under a temporary name, then renamed onto it; followed by
    `reserve` spaces (white space a JSON reader skips). When that fails for a full disk, `text` is
    written over the file already there if it fits in its size (padded with spaces): those blocks
    are the file's already, so the last word of a record still lands when no new file can be made."""
    path = Path(path)
    data = text.encode()
    staged = path.with_name(f".{path.name}.{os.getpid()}{TEMPORARY}")
    try:
        staged.write_bytes(data + b" " * reserve)
        os.replace(staged, path)
    except OSError as exc:
        staged.unlink(missing_ok=True)
        try:
            room = path.stat().st_size if is_disk_full(exc) and path.is_file() else -1
        except OSError:
            room = -1
        if room < len(data):
            raise
        with open(path, "r+b") as f:
            f.write(data + b" " * (room - len(data)))
    except BaseException:
        staged.unlink(missing_ok=True)
        raise


def _entries(folder: Path) -> dict[str, bool]:
    """Every entry under `folder`, by relative name: True for a regular file, False for anything
    else (a folder, a link, a device), without following links."""
    entries = {}
    for root, dirs, files in os.walk(folder):
        base = Path(root).relative_to(folder)
        for d in list(dirs):
            entries[(base / d).as_posix()] = False
            if os.path.islink(os.path.join(root, d)):
                dirs.remove(d)
        for f in files:
            full = os.path.join(root, f)
            entries[(base / f).as_posix()] = os.path.isfile(full) and not os.path.islink(full)
    return entries


def _holds_listed(folder_name: str, listed: dict) -> bool:
    return any(n.startswith(folder_name + "/") for n in listed)


def _unchanged(path: Path, entry: dict) -> bool:
    try:
        return path.stat().st_size == entry["size"] and _digest(path) == entry["sha256"]
    except (OSError, KeyError, TypeError):
        return False


def _read_manifest(folder: Path) -> dict | None:
    try:
        record = json.loads((folder / MANIFEST).read_text())
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    if not (isinstance(record, dict) and record.get("written_by") == "f16sim"
            and isinstance(record.get("kind"), str) and isinstance(record.get("files"), dict)
            and (record.get("owner") is None or isinstance(record.get("owner"), str))):
        return None
    record["files"] = {n: e for n, e in record["files"].items()
                       if isinstance(n, str) and (e == WRITING or isinstance(e, dict))}
    return record


def claim_file(path: Path, what: str, recognise: Callable[[Path], bool], option: str = "--out") -> Path:
    """The file `path` a one-file command writes: refused (OutputFolderError) if it is a folder, or
    an existing file `recognise` does not know as one the suite wrote; its folder created."""
    path = Path(path)
    where = f"{option} {path}"
    if path.is_dir():
        raise OutputFolderError(f"{where}: is a folder; {what} is one file: give a file name")
    if path.exists() or path.is_symlink():
        if path.is_symlink() or not path.is_file() or not recognise(path):
            raise OutputFolderError(f"{where}: exists and is not {what} f16sim wrote; it is not replaced: "
                                    f"choose another name, or remove it")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if not os.access(path.parent, os.W_OK | os.X_OK):
            raise PermissionError(errno.EACCES, "Permission denied")
    except OSError as exc:
        raise OutputFolderError(f"{where}: cannot create or write its folder: {exc.strerror or exc}") from None
    return path


@contextmanager
def replaced_atomically(path: Path) -> Iterator[Path]:
    """A temporary path beside `path`; renamed onto it when the block ends without an exception."""
    path = Path(path)
    staged = path.with_name(f".{path.name}.{os.getpid()}{TEMPORARY}")
    try:
        yield staged
        os.replace(staged, path)
    except BaseException:
        staged.unlink(missing_ok=True)
        raise


class Interrupted(KeyboardInterrupt):
    """Ctrl-C, after what was recorded is kept: the message says what was kept and where."""

    kept: list[Path] = []  # the files drawn whole, when the drawing was interrupted


class PlotError(RuntimeError):
    """A plot that could not be drawn: the message names the file and the error, in one line."""

    drawn: list[Path] = []  # the files the other plots wrote


def plots_counted(n: int) -> str:
    return f"{n} plot{'s' if n != 1 else ''}"


PNG_END = b"IEND\xaeB`\x82"  # a PNG file's last chunk (type and CRC): the file is whole


def png_whole(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            f.seek(-len(PNG_END), os.SEEK_END)
            return f.read() == PNG_END
    except OSError:
        return False


def staging_folder(output: OutputFolder) -> Path:
    """The temporary folder inside `output` that drawn_into draws into."""
    return output.path / f".drawing.{os.getpid()}{TEMPORARY}"


def drawn_into(output: OutputFolder, draw: Callable[[Path], list[Path]],
               whole: Callable[[Path], bool] = png_whole) -> list[Path]:
    """The files `draw(folder)` writes (plots), drawn into a temporary folder inside the output and
    then moved into place and recorded; returns their places. A file replaces one already there
    only if the manifest lists it unchanged (OutputFolderError otherwise, before any is moved).
    Ctrl-C while drawing: the files drawn whole are moved in, the rest removed, and Interrupted
    says how many were kept; a plot that failed (PlotError): the others are moved in, and the
    error's `drawn` lists them."""
    staging = staging_folder(output)
    staging.mkdir(exist_ok=True)  # made already when the drawing began beside other work
    try:
        try:
            drawn = [Path(p).name for p in draw(staging) if (staging / Path(p).name).is_file()]
        except KeyboardInterrupt:
            kept = output._move_in(staging, sorted(p.name for p in staging.iterdir() if whole(p)))
            interrupted = Interrupted(f"interrupted while drawing: {plots_counted(len(kept))} drawn whole and kept "
                                      f"in {output.path}")
            interrupted.kept = kept
            raise interrupted from None
        except PlotError as exc:  # the other plots are kept
            exc.drawn = output._move_in(staging, [p.name for p in exc.drawn if whole(staging / p.name)])
            raise
        return output._move_in(staging, drawn)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
