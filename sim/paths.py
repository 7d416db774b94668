"""Where the project's data files live, which scenario files a suite holds (``suite_files``), and whether an output
can be written somewhere (``unwritable``, ``check_output``).

The MJCF models ship inside the package (``quadtrack/assets``, package data) in a regular install; in a checkout
(an editable install, or the tests) they are the repository's ``assets/`` beside ``sim/``. Scenario files are
the repository's ``scenarios/``: the CLI takes them as paths.
"""

import errno
import os
from collections.abc import Sequence
from pathlib import Path

from quadtrack.errors import ConfigError

_PACKAGE = Path(__file__).resolve().parent
ROOT = _PACKAGE.parent
ASSETS = _PACKAGE / "assets" if (_PACKAGE / "assets" / "scene.xml").is_file() else ROOT / "assets"
SCENE_XML = ASSETS / "scene.xml"
SCENARIOS = ROOT / "scenarios"


def unwritable(directory: Path) -> str | None:
    """Why no file can be written in ``directory`` (made first if missing), or None: a temporary file is created
    and removed in its nearest existing ancestor. Permission bits are not enough: root passes ``os.access`` in
    ``/proc``, a read-only mount passes it too."""
    import tempfile

    place = directory
    while not place.exists() and place != place.parent:
        place = place.parent
    if not place.is_dir():
        return f"{place} is not a directory"
    try:
        fd, probe = tempfile.mkstemp(prefix=".quadtrack-probe-", dir=place)
    except OSError as exc:  # /proc says ENOENT: no reason worth showing
        why = f": {exc.strerror}" if exc.strerror and exc.errno != errno.ENOENT else ""
        return f"{place} is not a writable directory{why}"
    os.close(fd)
    Path(probe).unlink(missing_ok=True)
    return None


def same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def check_output(path: Path, what: str, inputs: Sequence[Path], suffix: str | None = None) -> None:
    """Refuse an output path before anything runs: the input itself, a directory, a wrong suffix, or a place
    that cannot be written."""
    if any(same_file(path, i) for i in inputs):
        raise ConfigError(f"refusing to overwrite the input with the {what}", source=str(path))
    if path.is_dir():
        raise ConfigError(f"is a directory; give a file name for the {what}", source=str(path))
    if suffix is not None and path.suffix != suffix:
        raise ConfigError(f"a {what} path must end in {suffix}", source=str(path))
    why = unwritable(path.parent)  # a file made and removed there: /proc and read-only mounts fail it
    if why is not None:
        raise ConfigError(f"cannot write the {what} here ({why})", source=str(path))


def suite_files(suites: list[Path]) -> list[Path]:
    """The scenario files of ``suites``, in order: a file as given; a directory's ``*.yaml``/``*.yml`` files and
    those of its subfolders at any depth (``scenarios`` is every suite), a folder's own files first (by name), then
    each subfolder's in turn (by name), so that a suite's scenarios stay together. Folders whose name starts with a
    dot are not read. A file reached twice (``scenarios scenarios/paper``) counts once."""
    files: list[Path] = []
    seen: set[Path] = set()
    for s in suites:
        if s.is_dir():
            found = sorted(
                (p for p in s.rglob("*") if p.suffix in (".yaml", ".yml") and p.is_file() and not _hidden(p, s)),
                key=lambda p: (p.parent.relative_to(s).parts, p.name),
            )
            if not found:
                raise ConfigError("no scenario files (*.yaml) in this directory or its subfolders", source=str(s))
        elif s.is_file():
            found = [s]
        else:
            raise ConfigError("no such file or directory", source=str(s))
        for f in found:
            key = f.resolve()
            if key not in seen:
                seen.add(key)
                files.append(f)
    return files


def _hidden(path: Path, root: Path) -> bool:
    return any(part.startswith(".") for part in path.relative_to(root).parts)
