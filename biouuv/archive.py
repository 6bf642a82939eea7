"""Untrusted archives (FMU, SSP): extraction that refuses path escapes and zip bombs; XML without entities.

An FMU or SSP file from another tool is input we did not write. Extraction refuses
- members whose path is absolute, has a drive letter or backslash, or climbs out with ``..`` (zip-slip);
- symbolic links (a link could point outside the target folder);
- archives whose declared or actual uncompressed size exceeds :data:`MAX_TOTAL_BYTES`, with more than
  :data:`MAX_MEMBERS` members, or a member compressed more than :data:`MAX_RATIO` : 1 (zip bombs).
XML files are refused when they declare a DTD or entities (``<!DOCTYPE``/``<!ENTITY``): FMI and SSP
schemas need neither, and entity expansion is the way to XXE and "billion laughs" attacks.
"""

from __future__ import annotations

import stat
import zipfile
from pathlib import Path, PurePosixPath

MAX_TOTAL_BYTES = 2 * 1024**3  # 2 GiB uncompressed
MAX_MEMBERS = 20_000
MAX_RATIO = 200  # uncompressed : compressed, per member above 1 MiB
_CHUNK = 1 << 20


class ArchiveError(Exception):
    """An archive refused as unsafe or unreadable (the message names the file and the member)."""


def _check_member(archive: Path, info: zipfile.ZipInfo) -> PurePosixPath:
    name = info.filename
    if "\\" in name or ":" in name or name.startswith("/"):
        raise ArchiveError(f"{archive}: refused member {name!r}: absolute path, drive letter or backslash")
    path = PurePosixPath(name)
    if any(part == ".." for part in path.parts):
        raise ArchiveError(f"{archive}: refused member {name!r}: its path escapes the target folder")
    mode = info.external_attr >> 16
    if stat.S_ISLNK(mode):
        raise ArchiveError(f"{archive}: refused member {name!r}: symbolic links are not allowed")
    if info.file_size > 1 << 20 and info.compress_size and info.file_size / info.compress_size > MAX_RATIO:
        raise ArchiveError(
            f"{archive}: refused member {name!r}: compression ratio "
            f"{info.file_size / info.compress_size:.0f}:1 looks like a zip bomb"
        )
    return path


def safe_extract(archive: Path, target: Path) -> None:
    """Extract ``archive`` into ``target`` after the checks above; raises :class:`ArchiveError`."""
    archive = Path(archive)
    target = Path(target).resolve()
    try:
        zf = zipfile.ZipFile(archive)
    except (zipfile.BadZipFile, OSError) as exc:
        raise ArchiveError(f"{archive}: not a zip archive ({exc})") from exc
    with zf:
        members = zf.infolist()
        if len(members) > MAX_MEMBERS:
            raise ArchiveError(f"{archive}: refused: {len(members)} members (limit {MAX_MEMBERS})")
        declared = sum(m.file_size for m in members)
        if declared > MAX_TOTAL_BYTES:
            raise ArchiveError(
                f"{archive}: refused: {declared / 1024**3:.1f} GiB uncompressed (limit "
                f"{MAX_TOTAL_BYTES / 1024**3:.0f} GiB) — a zip bomb or not an FMU"
            )
        written = 0
        for info in members:
            rel = _check_member(archive, info)
            dest = target.joinpath(*rel.parts)
            if not dest.resolve().is_relative_to(target):
                raise ArchiveError(f"{archive}: refused member {info.filename!r}: escapes the target folder")
            if info.is_dir():
                dest.mkdir(parents=True, exist_ok=True)
                continue
            dest.parent.mkdir(parents=True, exist_ok=True)
            with zf.open(info) as src, open(dest, "wb") as out:
                while chunk := src.read(_CHUNK):
                    written += len(chunk)
                    if written > MAX_TOTAL_BYTES:  # the declared sizes lied
                        raise ArchiveError(f"{archive}: refused: expands beyond {MAX_TOTAL_BYTES} bytes")
                    out.write(chunk)
            if (info.external_attr >> 16) & 0o111:
                dest.chmod(0o755)


def check_xml_text(data: bytes, where: str) -> None:
    """Refuse XML that declares a DTD or entities (XXE, billion laughs)."""
    head = data.upper()
    if b"<!DOCTYPE" in head or b"<!ENTITY" in head:
        raise ArchiveError(f"{where}: refused: the XML declares a DTD or entities, which FMI/SSP files never need")


def check_model_description_xml(path: Path, archive: Path) -> None:
    """Check the extracted ``modelDescription.xml`` of ``archive`` exists and is entity-free."""
    if not path.is_file():
        raise ArchiveError(f"{archive}: no modelDescription.xml at the top of the archive — not an FMU")
    check_xml_text(path.read_bytes(), f"{archive}: modelDescription.xml")
