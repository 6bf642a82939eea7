"""Crafted FMU archives are refused with a clear message by `biouuv run` (exit 2), `biouuv validate`
(exit 1: not clean) and `biouuv info` (exit 2) — no traceback, nothing written outside the extraction
folder, nothing of the archive executed. The archives are built here from a real FMU plus one bad member
(the zip bombs without writing gigabytes: a patched size field, or a few MB of zeros)."""

from __future__ import annotations

import stat
import struct
import uuid
import warnings
import zipfile
from pathlib import Path

import pytest

from biouuv.archive import ArchiveError, check_xml_text
from biouuv.cli import main

XXE = """<?xml version="1.0" encoding="UTF-8"?>
<!DOCTYPE fmiModelDescription [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>
<fmiModelDescription fmiVersion="2.0" modelName="&xxe;" guid="x"><CoSimulation modelIdentifier="x"/>
<ModelVariables/><ModelStructure/></fmiModelDescription>
"""
LAUGHS = (
    '<?xml version="1.0"?>\n<!DOCTYPE lolz [<!ENTITY lol "lol">'
    + "".join(f'<!ENTITY lol{i} "{("&lol" + str(i - 1) + ";") * 10 if i > 1 else "&lol;" * 10}">' for i in range(1, 10))
    + ']>\n<fmiModelDescription fmiVersion="2.0" modelName="&lol9;" guid="x"/>\n'
)


def _copy_with(source: Path, target: Path, extra=None, replace_md: bytes | None = None, skip_md: bool = False) -> Path:
    """``source`` with its modelDescription replaced/dropped and ``extra(zip)`` adding bad members."""
    with zipfile.ZipFile(source) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            if info.filename == "modelDescription.xml":
                if skip_md:
                    continue
                if replace_md is not None:
                    dst.writestr(info, replace_md)
                    continue
            dst.writestr(info, src.read(info.filename))
        if extra is not None:
            extra(dst)
    return target


def _patch_sizes(path: Path, member: str, size: int) -> None:
    """Declare ``size`` bytes uncompressed for ``member`` (local and central headers) — a zip bomb's lie."""
    data = bytearray(path.read_bytes())
    name = member.encode()
    for signature, offset in ((b"PK\x03\x04", 22), (b"PK\x01\x02", 24)):
        start = 0
        while (at := data.find(signature, start)) >= 0:
            name_at = at + (30 if signature == b"PK\x03\x04" else 46)
            if data[name_at : name_at + len(name)] == name:
                data[at + offset : at + offset + 4] = struct.pack("<I", size)
            start = at + 4
    path.write_bytes(bytes(data))


def _member(name: str, data: bytes = b"evil", mode: int | None = None):
    def add(zf: zipfile.ZipFile) -> None:
        info = zipfile.ZipInfo(name)
        if mode is not None:
            info.external_attr = mode << 16
        zf.writestr(info, data)

    return add


MARKER = f"biouuv_zip_slip_{uuid.uuid4().hex[:8]}.txt"


def _craft(kind: str, base: Path, folder: Path) -> Path:
    target = folder / f"{kind}.fmu"
    if kind == "zip_slip":
        return _copy_with(base, target, _member(f"../{MARKER}"))
    if kind == "zip_slip_nested":
        return _copy_with(base, target, _member(f"resources/../../{MARKER}"))
    if kind == "absolute_path":
        return _copy_with(base, target, _member(f"/tmp/{MARKER}"))
    if kind == "drive_letter":
        return _copy_with(base, target, _member(f"C:\\temp\\{MARKER}"))
    if kind == "symlink":
        return _copy_with(base, target, _member("resources/passwd", b"/etc/passwd", stat.S_IFLNK | 0o777))
    if kind == "bomb_declared_size":
        _copy_with(base, target, _member("resources/huge.bin", b"x" * 1024))
        _patch_sizes(target, "resources/huge.bin", 0xF000_0000)  # 3.75 GiB declared
        return target
    if kind == "bomb_ratio":

        def zeros(zf: zipfile.ZipFile) -> None:
            zf.writestr(zipfile.ZipInfo("resources/zeros.bin"), bytes(8 << 20), compress_type=zipfile.ZIP_DEFLATED)

        return _copy_with(base, target, zeros)
    if kind == "lying_size":
        _copy_with(base, target, _member("resources/lie.bin", b"y" * 4096))
        _patch_sizes(target, "resources/lie.bin", 16)
        return target
    if kind == "duplicate_member":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # zipfile warns about the duplicate: that is the point
            return _copy_with(base, target, _member("modelDescription.xml", XXE.encode()))
    if kind == "xxe":
        return _copy_with(base, target, replace_md=XXE.encode())
    if kind == "billion_laughs":
        return _copy_with(base, target, replace_md=LAUGHS.encode())
    if kind == "utf16_doctype":
        return _copy_with(base, target, replace_md=XXE.replace("UTF-8", "UTF-16").encode("utf-16"))
    if kind == "no_model_description":
        return _copy_with(base, target, skip_md=True)
    if kind == "not_a_zip":
        target.write_bytes(b"this is not an FMU\n" * 100)
        return target
    if kind == "truncated":
        target.write_bytes(base.read_bytes()[:5000])
        return target
    raise ValueError(kind)


CASES = {
    "zip_slip": "its path escapes the target folder",
    "zip_slip_nested": "its path escapes the target folder",
    "absolute_path": "absolute path, drive letter or backslash",
    "drive_letter": "absolute path, drive letter or backslash",
    "symlink": "symbolic links are not allowed",
    "bomb_declared_size": "GiB uncompressed",
    "bomb_ratio": "looks like a zip bomb",
    "lying_size": "damaged or unsupported zip archive",
    "duplicate_member": "'modelDescription.xml' appears twice, with different content",
    "xxe": "the XML declares a DTD or entities",
    "billion_laughs": "the XML declares a DTD or entities",
    "utf16_doctype": "not UTF-8",
    "no_model_description": "no modelDescription.xml",
    "not_a_zip": "not a zip archive",
    "truncated": "not a zip archive",
}


@pytest.fixture(scope="module")
def crafted(fmu_dir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("crafted")
    return {kind: _craft(kind, fmu_dir / "FaultInjector.fmu", folder) for kind in CASES}


def _no_traceback(err: str) -> None:
    assert "Traceback" not in err and "internal error" not in err


@pytest.mark.parametrize("kind", list(CASES))
def test_run_refuses_the_archive(kind, crafted, tmp_path, capsys):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        f"name: crafted\nexperiment: {{stop: 0.1, step: 0.01}}\ncomponents:\n  x: {{fmu: {crafted[kind]}}}\n"
    )
    code = main(["run", str(scenario), "--out", str(tmp_path / "out"), "--no-plot"])
    err = capsys.readouterr().err
    assert code == 2, err
    _no_traceback(err)
    assert err.startswith("error: ") and "components.x.fmu" in err and f"{kind}.fmu" in err
    assert CASES[kind] in err, err
    assert not (tmp_path / "out" / "results.csv").exists()
    assert not (Path("/tmp") / MARKER).exists() and not (crafted[kind].parent.parent / MARKER).exists()


@pytest.mark.parametrize("kind", list(CASES))
def test_validate_reports_the_archive_as_unclean(kind, crafted, capsys):
    code = main(["validate", str(crafted[kind])])
    out, err = capsys.readouterr()
    assert code == 1, out + err
    _no_traceback(err + out)
    assert f"{kind}.fmu: 1 problem(s)" in out and CASES[kind] in out, out


@pytest.mark.parametrize("kind", list(CASES))
def test_info_refuses_the_archive(kind, crafted, capsys):
    code = main(["info", str(crafted[kind])])
    out, err = capsys.readouterr()
    assert code == 2, out + err
    _no_traceback(err)
    assert err.startswith("error: ") and CASES[kind] in err, err


def test_the_untouched_fmu_is_accepted(fmu_dir, capsys):
    assert main(["validate", str(fmu_dir / "FaultInjector.fmu")]) == 0
    assert main(["info", str(fmu_dir / "FaultInjector.fmu")]) == 0
    assert "fail_time" in capsys.readouterr().out


@pytest.mark.parametrize(
    "xml",
    [
        b'<?xml version="1.0" encoding="ISO-8859-1"?><fmiModelDescription/>',
        '<?xml version="1.0" encoding="UTF-16"?><!doctype x><x/>'.encode("utf-16-le"),  # no BOM
        b"<?xml version='1.0'?>\n<!EnTiTy x 'y'>",
        b"\xff\xfe<\x00?\x00",
    ],
)
def test_xml_checks_cannot_be_dodged_by_encoding_or_case(xml):
    with pytest.raises(ArchiveError):
        check_xml_text(xml, "md")


def test_plain_utf8_xml_with_a_bom_passes():
    """A BOM is allowed (and looked past): the same document passes, and with a DTD after the BOM it is still
    refused — the check reads the text behind the BOM rather than skipping files that start with one."""
    head = b'\xef\xbb\xbf<?xml version="1.0" encoding="utf-8"?>'
    assert check_xml_text(head + b"<fmiModelDescription/>", "md") is None
    with pytest.raises(ArchiveError, match="md: refused"):
        check_xml_text(head + b"<!DOCTYPE x [<!ENTITY a 'b'>]><fmiModelDescription/>", "md")
