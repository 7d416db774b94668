"""Where the project's data files live, and whether an output can be written somewhere (``unwritable``).

The MJCF models ship inside the package (``quadtrack/assets``, package data) in a regular install; in a checkout
(an editable install, or the tests) they are the repository's ``assets/`` beside ``sim/``. Scenario files are
the repository's ``scenarios/``: the CLI takes them as paths.
"""

import errno
import os
from pathlib import Path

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
