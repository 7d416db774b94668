"""Build the documentation site and open every page in headless Chromium: ``python docs/site_check.py [--shot PNG]``.

The site is built with ``mkdocs build --strict`` into a temporary directory and served on 127.0.0.1. Every page is
opened by ``docs/site_check.js`` (playwright-core). A page that does not load, a console error, an uncaught
exception or a failed request is a problem: each is printed, and the exit code is 1. With ``--shot PNG`` the home
page's screenshot is taken by the screenshot tool's ``shot_min.js``, beside ``rrd_shot.sh``
(``docs/make_figures.py`` says where it is found).

It needs the ``[docs]`` extra, Chromium, and playwright-core from npm in ``RRD_SHOT_NODE`` (default
``~/.cache/rrd-shot``, where ``rrd_shot.sh`` installs it on first use). Exit codes: 0 every page is clean, 1 a
problem, 2 a missing tool or a build that failed.
"""

from __future__ import annotations

import argparse
import functools
import http.server
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "docs"))
from make_figures import rrd_shot  # noqa: E402  (the screenshot tool's place: one rule for both scripts)

NODE_DIR = Path(os.environ.get("RRD_SHOT_NODE", str(Path.home() / ".cache" / "rrd-shot")))


def pages(site: Path) -> list[str]:
    """Every page of the built site, as URL paths (``index.html`` files; the search index and assets left out)."""
    found = sorted(p.relative_to(site).as_posix() for p in site.rglob("index.html"))
    return ["" if p == "index.html" else p[: -len("index.html")] for p in found if not p.startswith("assets/")]


def missing() -> str | None:
    if shutil.which("chromium") is None and "CHROMIUM" not in os.environ:
        return "Chromium is not installed (apt-get install -y --no-install-recommends chromium fonts-dejavu-core)"
    if shutil.which("node") is None:
        return "node is not installed"
    if not (NODE_DIR / "node_modules" / "playwright-core").is_dir():
        return f"no playwright-core in {NODE_DIR} (npm install --prefix {NODE_DIR} playwright-core@1)"
    return None


class Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:
        return None


def serve(site: Path) -> tuple[http.server.ThreadingHTTPServer, str]:
    handler = functools.partial(Quiet, directory=str(site))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python docs/site_check.py", description=__doc__.split("\n")[0])
    parser.add_argument("--shot", type=Path, help="also write the home page's screenshot here")
    parser.add_argument("--wait-ms", type=int, default=3000, help="how long the home page settles before the shot")
    args = parser.parse_args(argv)
    why = missing()
    if why is not None:
        print(f"site_check: {why}", file=sys.stderr)
        return 2
    env = {**os.environ, "NODE_PATH": str(NODE_DIR / "node_modules"), "NO_MKDOCS_2_WARNING": "1"}
    with tempfile.TemporaryDirectory(prefix="quadtrack-site-") as tmp:
        site = Path(tmp) / "site"
        build = [sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "-d", str(site)]
        if subprocess.run(build, cwd=ROOT, env=env).returncode != 0:
            print("site_check: mkdocs build --strict failed", file=sys.stderr)
            return 2
        server, base = serve(site)
        try:
            check = ["node", str(ROOT / "docs" / "site_check.js"), base, *pages(site)]
            code = subprocess.run(check, cwd=ROOT, env=env).returncode
            if code == 0 and args.shot is not None:
                tool = rrd_shot()
                shot_js = (tool if tool.is_absolute() else ROOT / tool).parent / "shot_min.js"
                shot = ["node", str(shot_js), base, str(args.shot), str(args.wait_ms)]
                code = subprocess.run(shot, cwd=ROOT, env=env).returncode
        finally:
            server.shutdown()
    return 0 if code == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
