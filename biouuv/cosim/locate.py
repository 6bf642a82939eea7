"""Where each component's FMU comes from, and its model description.

A component's ``fmu`` is either a name — ``fmus/<name>.fmu``, built from ``components/`` when missing or stale —
or a path to any ``.fmu`` file, relative to the scenario file. With ``native`` (``biouuv run --native``) a name
means the native twin ``fmus/native/<name>.fmu`` (:mod:`biouuv.native.build`), built when missing or stale; a
component without a native twin is an error naming it. :func:`load_descriptions` loads each file once
(instances of the same FMU share its description); every problem is a
:class:`~biouuv.scenario.ScenarioError` naming the scenario line (exit 2).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from biouuv.cosim.fmu import FmuDescription, FmuError, missing_file
from biouuv.scenario import Scenario, did_you_mean


def find_project_root(start: Path) -> Path | None:
    """The nearest folder at or above ``start`` with a ``pyproject.toml`` and a ``components`` folder."""
    for folder in [start, *start.parents]:
        if (folder / "pyproject.toml").is_file() and (folder / "components").is_dir():
            return folder
    return None


def default_fmu_dir(scenario_path: Path) -> Path:
    """The project's ``fmus/`` folder (the project of the scenario file, else of the working folder)."""
    root = find_project_root(scenario_path.resolve().parent) or find_project_root(Path.cwd())
    return (root or Path.cwd()) / "fmus"


def resolve_fmu_paths(
    scenario: Scenario,
    fmu_dir: Path,
    build: bool,
    say: Callable[[str], None] = lambda message: None,
    native: bool = False,
) -> dict[str, Path]:
    """Instance → FMU file; builds our own components into ``fmu_dir`` (``fmu_dir/native`` for the native twins)
    when missing or stale."""
    from biouuv.build import BuildError, build_component, discover_components, is_up_to_date

    if native:
        from biouuv.native.build import NATIVE_COMPONENTS, build_native_component
        from biouuv.native.build import is_up_to_date as native_up_to_date

    components = None
    paths: dict[str, Path] = {}
    for name, comp in scenario.components.items():
        ref = comp.fmu
        key = f"components.{name}.fmu"
        if "\x00" in ref:
            raise scenario.error("an FMU name or path cannot contain a NUL character", comp.line, key)
        if ref.endswith(".fmu") or "/" in ref or os.sep in ref:
            path = Path(ref)
            if not path.is_absolute():
                path = scenario.path.parent / path
            if not _is_file(path):
                raise scenario.error(missing_file(path, "FMU file"), comp.line, key)
            paths[name] = path.resolve()
            continue
        path = fmu_dir / "native" / f"{ref}.fmu" if native else fmu_dir / f"{ref}.fmu"
        if not build and _is_file(path) and (not native or ref in NATIVE_COMPONENTS):
            # --no-build and the file is there: components/ need not be imported (about a second, most of a
            # short run's start-up, e.g. each run of a sweep)
            paths[name] = path
            continue
        if components is None:
            try:
                components = discover_components()
            except BuildError as exc:
                raise scenario.error(str(exc), comp.line, key) from exc
        if native:
            if ref not in NATIVE_COMPONENTS:
                what = "component" if ref in components else "FMU"
                raise scenario.error(
                    f"--native: {what} '{ref}' (instance {name}) has no native twin yet "
                    f"(native: {', '.join(NATIVE_COMPONENTS)})",
                    comp.line,
                    key,
                )
            path = fmu_dir / "native" / f"{ref}.fmu"
            if build:
                try:
                    if not native_up_to_date(components[ref], path):
                        say(f"building native {ref} -> {path}")
                        build_native_component(components[ref], fmu_dir / "native")
                except BuildError as exc:
                    raise scenario.error(f"cannot build native component {ref}: {exc}", comp.line, key) from exc
            if not _is_file(path):
                raise scenario.error(f"no native FMU {path} (build it with 'biouuv build --native')", comp.line, key)
            paths[name] = path
            continue
        path = fmu_dir / f"{ref}.fmu"
        if ref in components and build:
            try:
                if not is_up_to_date(components[ref], path):
                    say(f"building {ref} -> {path}")
                    build_component(components[ref], fmu_dir)
            except BuildError as exc:
                raise scenario.error(f"cannot build component {ref}: {exc}", comp.line, key) from exc
        if not _is_file(path):
            known = sorted(set(components) | {p.stem for p in fmu_dir.glob("*.fmu")})
            raise scenario.error(
                f"unknown FMU '{ref}'{did_you_mean(ref, known)}: no {path} and no component of that name "
                f"(known: {', '.join(known) or 'none'}; a path to a .fmu file also works)",
                comp.line,
                key,
            )
        paths[name] = path
    return paths


def load_descriptions(scenario: Scenario, paths: dict[str, Path]) -> dict[str, FmuDescription]:
    """Each instance's model description (one per distinct file); on an error the ones loaded are closed."""
    loaded: dict[Path, FmuDescription] = {}
    descriptions: dict[str, FmuDescription] = {}
    for name, path in paths.items():
        if path not in loaded:
            try:
                loaded[path] = FmuDescription.load(path)
            except FmuError as exc:
                for desc in loaded.values():
                    desc.close()
                comp = scenario.components[name]
                raise scenario.error(str(exc), comp.line, f"components.{name}.fmu") from exc
        descriptions[name] = loaded[path]
    return descriptions


def _is_file(path: Path) -> bool:
    """``path.is_file()``, False also for names the OS refuses (too long, …)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False
