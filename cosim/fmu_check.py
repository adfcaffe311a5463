"""Untrusted-input checks for FMUs and SSP archives, applied before anything runs.

An archive is refused (:class:`UntrustedInputError`) when a member would land
outside its extraction folder (an absolute path, a drive letter, a backslash,
a ``..`` component), when a member is a symbolic link, when two members share
a name, or when it unpacks to more than ``max_bytes``.  An FMU is also refused
when its model description does not pass :func:`fmpy.validation.validate_fmu`,
is not FMI 2.0 co-simulation, when it ships no binary for this platform, or
when that binary is not fit to load here (:mod:`vsensor.cosim.elf_check`: a
truncated or empty file, segments past its end, another architecture, a
missing FMI 2.0 co-simulation function), so a damaged FMU is refused with its
name instead of crashing the process inside the library load.
:func:`safe_extract` re-checks every member while it writes, so a checked
archive is the only kind it ever unpacks.
"""

from __future__ import annotations

import functools
import os
import stat
import sys
import zipfile
import zlib
from pathlib import Path, PurePosixPath

import fmpy
from fmpy.model_description import ModelDescription
from fmpy.validation import validate_fmu

from .elf_check import check_shared_object

#: Largest total size an archive may unpack to (a guard against zip bombs).
DEFAULT_MAX_BYTES = 2 * 1024**3


class UntrustedInputError(ValueError):
    """An FMU or SSP archive was refused; the message names the file and the reason."""


def _member_problem(info: zipfile.ZipInfo) -> str | None:
    name = info.filename
    mode = info.external_attr >> 16
    if stat.S_ISLNK(mode):
        return f'member "{name}" is a symbolic link'
    if "\\" in name:
        return f'member "{name}" contains a backslash'
    if name.startswith("/") or ":" in name:
        return f'member "{name}" is an absolute path or names a drive'
    parts = PurePosixPath(name).parts
    if ".." in parts:
        return f'member "{name}" climbs out of the archive with ".."'
    if not parts:
        return f'member "{name}" has an empty name'
    return None


def check_members(archive: Path, zf: zipfile.ZipFile, max_bytes: int = DEFAULT_MAX_BYTES) -> None:
    """Refuse an archive whose member list is unsafe to extract."""
    seen: set[str] = set()
    total = 0
    for info in zf.infolist():
        problem = _member_problem(info)
        if problem:
            raise UntrustedInputError(f"{archive}: refused: {problem}")
        key = info.filename.rstrip("/")
        if key in seen:
            raise UntrustedInputError(f'{archive}: refused: member "{info.filename}" appears twice')
        seen.add(key)
        total += info.file_size
    if total > max_bytes:
        raise UntrustedInputError(
            f"{archive}: refused: it unpacks to {total} bytes, more than the {max_bytes} allowed")


def _open_zip(archive: Path) -> zipfile.ZipFile:
    if not archive.is_file():
        raise UntrustedInputError(f"{archive}: no such file")
    if not zipfile.is_zipfile(archive):
        raise UntrustedInputError(f"{archive}: refused: not a ZIP archive")
    return zipfile.ZipFile(archive)


def safe_extract(archive: str | os.PathLike[str], dest: str | os.PathLike[str],
                 max_bytes: int = DEFAULT_MAX_BYTES) -> Path:
    """Check the archive's members, then unpack it into dest (created); return dest."""
    archive, dest = Path(archive), Path(dest)
    with _open_zip(archive) as zf:
        check_members(archive, zf, max_bytes)
        dest.mkdir(parents=True, exist_ok=True)
        root = dest.resolve()
        written = 0
        for info in zf.infolist():
            target = (root / info.filename).resolve()
            if target != root and root not in target.parents:
                raise UntrustedInputError(
                    f'{archive}: refused: member "{info.filename}" would land outside {root}')
            if info.is_dir():
                target.mkdir(parents=True, exist_ok=True)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            with zf.open(info) as src, open(target, "wb") as out:
                while chunk := src.read(1 << 20):
                    written += len(chunk)
                    if written > max_bytes:
                        raise UntrustedInputError(
                            f"{archive}: refused: it unpacks to more than {max_bytes} bytes")
                    out.write(chunk)
    return dest


def binary_member(md: ModelDescription) -> str:
    """The archive path of the co-simulation binary for this platform."""
    return f"binaries/{fmpy.platform}/{md.coSimulation.modelIdentifier}{fmpy.sharedLibraryExtension}"


def check_fmu(path: str | os.PathLike[str]) -> ModelDescription:
    """Refuse an unsafe or unusable FMU; return its (validated) model description."""
    path = Path(path)
    stamp = path.stat() if path.is_file() else None
    return _check_fmu_cached(str(path.resolve()), stamp.st_mtime_ns if stamp else 0,
                             stamp.st_size if stamp else 0)


@functools.lru_cache(maxsize=64)
def _check_fmu_cached(path_str: str, _mtime_ns: int, _size: int) -> ModelDescription:
    path = Path(path_str)
    with _open_zip(path) as zf:
        check_members(path, zf)
        names = set(zf.namelist())
        _check_crcs(path, zf)
        md = _check_model_description(path, names)
        _check_binary(path, zf, binary_member(md), names)
    return md


def _check_crcs(path: Path, zf: zipfile.ZipFile) -> None:
    """Every member decompresses and matches its checksum (a damaged archive is refused here)."""
    try:
        bad = zf.testzip()
    except (zipfile.BadZipFile, zlib.error, OSError, EOFError, NotImplementedError) as exc:
        raise UntrustedInputError(f"{path}: refused: the archive is damaged: {exc}") from None
    if bad is not None:
        raise UntrustedInputError(f'{path}: refused: the archive is damaged: member "{bad}" fails its checksum')


def _check_model_description(path: Path, names: set[str]) -> ModelDescription:
    if "modelDescription.xml" not in names:
        raise UntrustedInputError(f"{path}: refused: no modelDescription.xml")
    problems = validate_fmu(str(path))
    if problems:
        shown = "\n  ".join(str(p) for p in problems[:10])
        more = f"\n  ... and {len(problems) - 10} more" if len(problems) > 10 else ""
        raise UntrustedInputError(
            f"{path}: refused: the model description does not validate:\n  {shown}{more}")
    md = fmpy.read_model_description(str(path), validate=False)
    if md.fmiVersion != "2.0":
        raise UntrustedInputError(f"{path}: refused: FMI {md.fmiVersion}, only FMI 2.0 is supported")
    if md.coSimulation is None:
        raise UntrustedInputError(f"{path}: refused: the FMU does not support co-simulation")
    return md


def _check_binary(path: Path, zf: zipfile.ZipFile, binary: str, names: set[str]) -> None:
    if binary not in names:
        shipped = sorted({n.split("/")[1] for n in names
                          if n.startswith("binaries/") and n.count("/") >= 2 and n.split("/")[1]})
        raise UntrustedInputError(
            f"{path}: refused: no binary for this platform ({binary} is missing; "
            f"binaries shipped: {', '.join(shipped) or 'none'})")
    if sys.platform.startswith("linux"):
        data = zf.read(binary)              # readable: _check_crcs read it
        problems = check_shared_object(data)
        if problems:
            raise UntrustedInputError(f"{path}: refused: {binary} cannot be loaded: {'; '.join(problems)}")



def check_extracted_binary(fmu: str | os.PathLike[str], unzipdir: str | os.PathLike[str],
                           model_identifier: str) -> None:
    """Check the unpacked shared object right before it is loaded (the archive may have been
    checked earlier, or not at all when the model description came from elsewhere)."""
    if not sys.platform.startswith("linux"):
        return
    rel = f"binaries/{fmpy.platform}/{model_identifier}{fmpy.sharedLibraryExtension}"
    so = Path(unzipdir) / rel
    if not so.is_file():
        raise UntrustedInputError(f"{fmu}: refused: no binary for this platform ({rel} is missing)")
    problems = check_shared_object(so.read_bytes())
    if problems:
        raise UntrustedInputError(f"{fmu}: refused: {rel} cannot be loaded: {'; '.join(problems)}")
