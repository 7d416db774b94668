"""Long runs and signals: the figures the recording must meet, printed in one run.

1. Peak memory (max RSS of the ``quadtrack run`` process) of a 600 s run with and without recording, and of a
   3600 s run with recording; the recording is streamed in bounded chunks, so memory stays flat with duration.
2. ``rerun rrd verify`` time of the 600 s recording, and the file's size.
3. SIGTERM: a run stopped by SIGTERM (also when started with SIGINT ignored, as a shell's background job is)
   ends ``interrupted`` with its metrics and a recording that verifies.

    python benchmarks/recording_scale.py [--long 3600] [--skip-long]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "scenarios" / "paper" / "straight_1.25.yaml"


def _quadtrack() -> list[str]:
    exe = shutil.which("quadtrack")
    return [exe] if exe else [sys.executable, "-m", "quadtrack"]


def peak_rss_mb(args: list[str]) -> tuple[float, float]:
    """(max RSS in MB, wall seconds) of one ``quadtrack`` command, measured by the kernel (wait4)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([*_quadtrack(), *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"quadtrack {' '.join(args)} failed: {proc.stderr.read().decode() if proc.stderr else ''}")
    return usage.ru_maxrss / 1024.0, wall


def verify_s(rrd: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(["rerun", "rrd", "verify", str(rrd)], check=True, capture_output=True)
    return time.perf_counter() - t0


def sigterm(tmp: Path, ignore_sigint: bool) -> str:
    """Start a long run, SIGTERM it after 3 s, report what it left."""
    rrd, metrics = tmp / "term.rrd", tmp / "term.json"
    preexec = (lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)) if ignore_sigint else None
    proc = subprocess.Popen(
        [*_quadtrack(), "run", str(PAPER), "--set", "duration_s=600", "--rrd", str(rrd), "--metrics", str(metrics)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        preexec_fn=preexec,
    )
    time.sleep(3.0)
    proc.send_signal(signal.SIGTERM)
    code = proc.wait(timeout=60)
    m = json.loads(metrics.read_text()) if metrics.exists() else None
    verified = (
        rrd.exists() and subprocess.run(["rerun", "rrd", "verify", str(rrd)], capture_output=True).returncode == 0
    )
    status = m["status"] if m else "no metrics"
    simulated = f"{m['sim_time_s']:.1f} s simulated" if m else ""
    return f"exit {code}, status {status}, {simulated}, recording {'verifies' if verified else 'MISSING/INVALID'}"


def library_mb() -> float:
    """Peak RSS that loading rerun (its Rust binary and pyarrow) adds to a process before anything is logged."""

    def peak(code: str) -> float:
        probe = code + "; import resource; print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)"
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
        return int(out.stdout.split()[-1]) / 1024.0

    return peak("import quadtrack.loop.closed_loop; import rerun") - peak("import quadtrack.loop.closed_loop")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--long", type=float, default=3600.0, help="duration of the long recorded run (s)")
    parser.add_argument("--skip-long", action="store_true")
    args = parser.parse_args()
    durations = [60.0, 600.0] + ([] if args.skip_long else [args.long])
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        print(f"peak RSS of `quadtrack run {PAPER.relative_to(ROOT)}` (paper 1.25 m/s), MB:")
        print(
            f"{'duration':>9} {'no rrd':>8} {'with rrd':>9} {'added':>7} {'file MB':>8} {'verify s':>9} {'wall s':>7}"
        )
        for duration in durations:
            base = ["run", str(PAPER), "--quiet", "--set", f"duration_s={duration:g}"]
            rrd = tmp / f"{duration:g}.rrd"
            bare, _ = peak_rss_mb([*base, "--no-rrd"])
            rec, wall = peak_rss_mb([*base, "--rrd", str(rrd)])
            print(f"{duration:>8g}s {bare:8.1f} {rec:9.1f} {rec - bare:+7.1f} {rrd.stat().st_size / 1e6:8.1f} "
                  f"{verify_s(rrd):9.1f} {wall:7.1f}")  # fmt: skip
            rrd.unlink()
        print(f"of the added memory, loading rerun itself (import, nothing logged): {library_mb():+.1f} MB")
        print("targets: 600 s added <= +50 MB, 3600 s with recording <= 500 MB, verify of 600 s < 30 s")
        print(f"SIGTERM after 3 s:                    {sigterm(tmp, ignore_sigint=False)}")
        print(f"SIGTERM, started with SIGINT ignored: {sigterm(tmp, ignore_sigint=True)}")


if __name__ == "__main__":
    main()
