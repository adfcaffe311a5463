"""The specs of the other structure types beside a selected spec: ``vsensor identify`` writes the best
candidate of each structure type it did not select into ``<stem>.structures/<structure>.json`` next to
``SPEC``, with ``owner.sha256``, the hash of the selected spec they were identified with. They are read
back only while that hash matches the spec beside them, so a spec identified again without them
(``--no-structures``) or replaced by hand never gets another identification's alternatives."""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path

OWNER = "owner.sha256"


def structures_dir(spec_path: Path) -> Path:
    """``<stem>.structures`` beside the spec at ``spec_path``."""
    return spec_path.with_name(f"{spec_path.stem}.structures")


def _digest(spec_path: Path) -> str:
    return hashlib.sha256(spec_path.read_bytes()).hexdigest()


def current(spec_path: Path) -> bool:
    """Whether :func:`structures_dir` holds the alternatives identified with the spec now at ``spec_path``
    (its owner hash matches; there may be none of them, when no other structure could be fitted)."""
    stamp = structures_dir(spec_path) / OWNER
    return spec_path.is_file() and stamp.is_file() and stamp.read_text().strip() == _digest(spec_path)


def structure_specs(spec_path: Path) -> list[Path]:
    """The alternatives of the spec at ``spec_path``, by structure name; none when they were not
    identified with it (no folder, or an owner hash that does not match)."""
    return sorted(structures_dir(spec_path).glob("*.json")) if current(spec_path) else []


def clear(spec_path: Path) -> None:
    """Remove the alternatives of ``spec_path`` (the folder, when there is one)."""
    folder = structures_dir(spec_path)
    if folder.is_dir():
        for p in folder.iterdir():
            p.unlink()
        folder.rmdir()


def write(spec_path: Path, others: Mapping[str, str]) -> list[Path]:
    """Write the JSON of each alternative (keyed by structure type) beside the spec already written at
    ``spec_path``, replacing what was there, and stamp them with its hash (last)."""
    clear(spec_path)
    folder = structures_dir(spec_path)
    folder.mkdir(parents=True)
    paths = []
    for structure, text in sorted(others.items()):
        path = folder / f"{structure}.json"
        path.write_text(text)
        paths.append(path)
    (folder / OWNER).write_text(_digest(spec_path))
    return paths
