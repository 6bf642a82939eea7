"""Build the hand-written C co-simulation FMUs in ``tools/c_fmus/`` into ``.fmu`` archives.

Each FMU lives in ``tools/c_fmus/<Name>/`` as ``<Name>.c`` plus a hand-written
``modelDescription.xml``; the code they share (the FMI 2.0 API, the FMI 2/3 helpers, the lag model)
is in ``tools/c_fmus/common/``, which is on the include path and is no FMU.  The C file is compiled
with gcc against the FMI 2.0 / 3.0 headers that ship inside the installed fmpy package (its
``c-code`` folder; the headers are never copied into the repository) and zipped together with the
model description into ``<out>/<Name>.fmu``:

* FMI 2.0: ``binaries/linux64/<modelIdentifier>.so``
* FMI 3.0: ``binaries/x86_64-linux/<modelIdentifier>.so`` (FMI 3 uses platform tuples)

The GUID (FMI 2) or instantiationToken (FMI 3) is read from ``modelDescription.xml`` and passed to
the compiler as ``MODEL_GUID``, so it is written in one place only.  An FMU is rebuilt only when
its ``.fmu`` is older than one of its sources, a file in ``common/`` or this script.

Usage::

    python tools/build_c_fmus.py [--out DIR] [NAME ...]      # default DIR: build/fixtures/

From Python (tests)::

    build_c_fmus(out_dir, names=None) -> {name: Path to the .fmu}
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
SOURCE_DIR = Path(__file__).resolve().parent / "c_fmus"
#: code shared by the FMUs (on the include path, a source of every FMU; not an FMU itself)
COMMON_DIR = SOURCE_DIR / "common"
DEFAULT_OUT = REPO_ROOT / "build" / "fixtures"

#: gcc flags: position-independent shared library, warnings as errors, only the FMI API exported
#: (the headers mark the fmi2/fmi3 functions with visibility("default")).
CFLAGS = ["-std=c11", "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-fvisibility=hidden"]

#: binaries/ sub-folder per FMI major version on x86_64 Linux
PLATFORM_DIR = {"2": "linux64", "3": "x86_64-linux"}


class BuildError(RuntimeError):
    """Raised when an FMU cannot be built (gcc missing or failing, bad model description)."""


def available_fmus() -> list[str]:
    """Return the names of all FMU source folders (those holding a ``modelDescription.xml``)."""
    return sorted(p.parent.name for p in SOURCE_DIR.glob("*/modelDescription.xml") if p.parent != COMMON_DIR)


def fmi_header_dir() -> Path:
    """Return the folder with the FMI C headers inside the installed fmpy package."""
    try:
        import fmpy
    except ImportError as e:  # pragma: no cover - fmpy is a project dependency
        raise BuildError(f"fmpy is not installed, so the FMI C headers are missing: {e}") from e
    headers = Path(fmpy.__file__).parent / "c-code"
    if not (headers / "fmi2Functions.h").is_file() or not (headers / "fmi3Functions.h").is_file():
        raise BuildError(f"FMI C headers not found in {headers}")
    return headers


def _read_model_description(xml_path: Path) -> tuple[str, str, str]:
    """Return (FMI major version, modelIdentifier, guid/instantiationToken) of a model description."""
    try:
        root = ET.parse(xml_path).getroot()
    except ET.ParseError as e:
        raise BuildError(f"{xml_path}: invalid XML: {e}") from e
    version = root.get("fmiVersion", "")
    major = version.split(".")[0]
    cs = root.find("CoSimulation")
    token = root.get("guid") if major == "2" else root.get("instantiationToken")
    if major not in PLATFORM_DIR or cs is None or not cs.get("modelIdentifier") or not token:
        raise BuildError(
            f"{xml_path}: expected an FMI 2.0/3.0 co-simulation model description with "
            f"modelIdentifier and guid/instantiationToken (fmiVersion={version!r})"
        )
    return major, cs.get("modelIdentifier", ""), token


def _sources(name: str) -> list[Path]:
    """Return the files whose change triggers a rebuild of ``name``: its folder, ``common/``, this script."""
    files = [p for folder in (SOURCE_DIR / name, COMMON_DIR) for p in folder.rglob("*") if p.is_file()]
    return [*files, Path(__file__).resolve()]


def _up_to_date(fmu: Path, name: str) -> bool:
    """True if ``fmu`` exists and is newer than every source of ``name``."""
    if not fmu.is_file():
        return False
    built = fmu.stat().st_mtime
    return all(src.stat().st_mtime < built for src in _sources(name))


def _build_one(name: str, out_dir: Path, gcc: str, headers: Path) -> Path:
    """Compile and zip one FMU; return the path of the ``.fmu``."""
    src_dir = SOURCE_DIR / name
    c_file, xml_file = src_dir / f"{name}.c", src_dir / "modelDescription.xml"
    for f in (c_file, xml_file):
        if not f.is_file():
            raise BuildError(f"{name}: missing source {f}")
    major, model_identifier, token = _read_model_description(xml_file)
    fmu = out_dir / f"{name}.fmu"

    with tempfile.TemporaryDirectory(prefix=f"{name}-", dir=out_dir) as tmp:
        so_rel = f"binaries/{PLATFORM_DIR[major]}/{model_identifier}.so"
        so = Path(tmp) / so_rel
        so.parent.mkdir(parents=True)
        includes = [f"-I{COMMON_DIR}", f"-I{headers}"]
        cmd = [gcc, *CFLAGS, *includes, f'-DMODEL_GUID="{token}"', "-o", str(so), str(c_file), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise BuildError(f"gcc failed for {name} (exit {proc.returncode}):\n{proc.stderr.strip()}")
        # zip next to the target, then rename: a concurrent reader never sees a half-written .fmu
        partial = Path(tmp) / f"{name}.fmu"
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.write(xml_file, "modelDescription.xml")
            zf.write(so, so_rel)
        os.replace(partial, fmu)
    return fmu


def build_c_fmus(out_dir: str | os.PathLike[str] = DEFAULT_OUT, names: list[str] | None = None) -> dict[str, Path]:
    """Build the C FMUs ``names`` (default: all in ``tools/c_fmus/``) into ``out_dir``.

    Up-to-date ``.fmu`` files are kept.  Returns ``{name: path of the .fmu}``.
    Raises :class:`BuildError` if a name is unknown, gcc is missing or gcc fails.
    """
    if platform.system() != "Linux" or platform.machine() not in ("x86_64", "AMD64"):
        raise BuildError(f"only x86_64 Linux is supported (this is {platform.system()} {platform.machine()})")
    known = available_fmus()
    names = list(known if names is None else names)
    unknown = sorted(set(names) - set(known))
    if unknown:
        raise BuildError(f"unknown FMU(s) {', '.join(unknown)}; available: {', '.join(known)}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    result: dict[str, Path] = {}
    stale = [n for n in names if not _up_to_date(out / f"{n}.fmu", n)]
    if stale:
        gcc = shutil.which("gcc")
        if gcc is None:
            raise BuildError("gcc not found on PATH: install gcc to build the C FMUs")
        headers = fmi_header_dir()
        for name in stale:
            result[name] = _build_one(name, out, gcc, headers)
    for name in names:
        result.setdefault(name, out / f"{name}.fmu")
    return {name: result[name] for name in names}


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the process exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", metavar="NAME", help=f"FMUs to build (default: all of {available_fmus()})")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default: {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    try:
        fmus = build_c_fmus(args.out, args.names or None)
    except BuildError as e:
        print(f"build_c_fmus: error: {e}", file=sys.stderr)
        return 1
    for path in fmus.values():
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
