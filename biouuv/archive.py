"""Untrusted archives (FMU, SSP): extraction that refuses path escapes and zip bombs; XML without entities.

An FMU or SSP file from another tool is input we did not write. Extraction refuses
- members whose path is absolute, has a drive letter or backslash, or climbs out with ``..`` (zip-slip);
- symbolic links (a link could point outside the target folder);
- archives whose declared or actual uncompressed size exceeds :data:`MAX_TOTAL_BYTES`, with more than
  :data:`MAX_MEMBERS` members, or a member compressed more than :data:`MAX_RATIO` : 1 (zip bombs);
- two members of the same name (which one a reader sees would depend on the reader);
- archives that are damaged, encrypted or use an unsupported compression (a clear message, not a crash).
XML files are refused when they declare a DTD or entities (``<!DOCTYPE``/``<!ENTITY``): FMI and SSP
schemas need neither, and entity expansion is the way to XXE and "billion laughs" attacks. They must be
UTF-8 (as FMI and SSP require): a UTF-16 file could hide ``<!DOCTYPE`` from a byte search, so NUL bytes
and an ``encoding`` other than UTF-8 in the XML declaration are refused too.
"""

from __future__ import annotations

import re
import stat
import zipfile
import zlib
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


_READ_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError, RuntimeError, ValueError)


def safe_extract(archive: Path, target: Path) -> None:
    """Extract ``archive`` into ``target`` after the checks above; raises :class:`ArchiveError`."""
    archive = Path(archive)
    target = Path(target).resolve()
    try:
        zf = zipfile.ZipFile(archive)
    except (*_READ_ERRORS,) as exc:
        raise ArchiveError(f"{archive}: not a zip archive ({exc})") from exc
    try:
        with zf:
            _extract(zf, archive, target)
    except ArchiveError:
        raise
    except _READ_ERRORS as exc:
        raise ArchiveError(f"{archive}: damaged or unsupported zip archive ({type(exc).__name__}: {exc})") from exc


def _extract(zf: zipfile.ZipFile, archive: Path, target: Path) -> None:
    members = zf.infolist()
    if len(members) > MAX_MEMBERS:
        raise ArchiveError(f"{archive}: refused: {len(members)} members (limit {MAX_MEMBERS})")
    declared = sum(m.file_size for m in members)
    if declared > MAX_TOTAL_BYTES:
        raise ArchiveError(
            f"{archive}: refused: {declared / 1024**3:.1f} GiB uncompressed (limit "
            f"{MAX_TOTAL_BYTES / 1024**3:.0f} GiB) — a zip bomb or not an FMU"
        )
    names: dict[str, tuple[bool, int, int]] = {}
    plan: list[tuple[zipfile.ZipInfo, Path]] = []
    for info in members:  # every member is checked before anything is written
        rel = _check_member(archive, info)
        key = info.filename.rstrip("/")
        content = (info.is_dir(), info.file_size, info.CRC)
        if key in names:
            if names[key] == content:  # the same folder or the same bytes twice (some zip writers do it)
                continue
            raise ArchiveError(
                f"{archive}: refused: the member {info.filename!r} appears twice, with different content"
            )
        names[key] = content
        dest = target.joinpath(*rel.parts)
        if not dest.resolve().is_relative_to(target):
            raise ArchiveError(f"{archive}: refused member {info.filename!r}: escapes the target folder")
        plan.append((info, dest))
    written = 0
    for info, dest in plan:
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


_ENCODING = re.compile(rb"""^\s*<\?xml[^>]*?\bencoding\s*=\s*["']([^"']*)["']""", re.IGNORECASE)


def check_xml_text(data: bytes, where: str) -> None:
    """Refuse XML that declares a DTD or entities (XXE, billion laughs), or that is not UTF-8."""
    if b"\x00" in data:
        raise ArchiveError(f"{where}: refused: the XML is not UTF-8 (it has NUL bytes; FMI/SSP files are UTF-8)")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ArchiveError(
            f"{where}: refused: the XML is not UTF-8 (byte {exc.start}; FMI/SSP files are UTF-8)"
        ) from None
    m = _ENCODING.match(data.removeprefix(b"\xef\xbb\xbf"))
    if m and m.group(1).decode("ascii", "replace").lower().replace("_", "-") not in ("utf-8", "utf8"):
        raise ArchiveError(
            f"{where}: refused: the XML declares encoding {m.group(1).decode('ascii', 'replace')!r}; "
            "FMI/SSP files are UTF-8"
        )
    head = text.upper()
    if "<!DOCTYPE" in head or "<!ENTITY" in head:
        raise ArchiveError(f"{where}: refused: the XML declares a DTD or entities, which FMI/SSP files never need")


def check_model_description_xml(path: Path, archive: Path) -> None:
    """Check the extracted ``modelDescription.xml`` of ``archive`` exists and is entity-free."""
    if not path.is_file():
        raise ArchiveError(f"{archive}: no modelDescription.xml at the top of the archive — not an FMU")
    check_xml_text(path.read_bytes(), f"{archive}: modelDescription.xml")


def unsupported_fmi_version(path: Path) -> str | None:
    """``FMI x is not supported …`` when the model description ``path`` declares an FMI version other than
    2.0 and 3.0 (read before fmpy parses the file: an FMI 1.0 description is laid out differently), else None."""
    from lxml import etree

    version = (
        etree.parse(str(path), etree.XMLParser(resolve_entities=False, no_network=True)).getroot().get("fmiVersion")
    )
    if str(version).split(".")[0] in ("2", "3"):
        return None
    return f"FMI {version or '(no fmiVersion)'} is not supported (FMI 2.0 and 3.0 are)"
