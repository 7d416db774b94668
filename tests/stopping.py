"""Stopping a quadtrack process the way a user does, for the tests that start one."""

from __future__ import annotations

import signal
import subprocess


def stop_with(proc: subprocess.Popen, sig: int, timeout: float) -> tuple[str, str]:
    """Send ``sig`` and wait for the process to end. A SIGINT that OSQP's own Ctrl-C listener drops (one landing
    after its last check of a solve: ``docs/cli.md``, Stopping) leaves the run going: a second one, 20 s later,
    stops it, as a user's second Ctrl-C would."""
    proc.send_signal(sig)
    try:
        return proc.communicate(timeout=20 if sig == signal.SIGINT else timeout)
    except subprocess.TimeoutExpired:
        if sig != signal.SIGINT:
            raise
    proc.send_signal(sig)
    return proc.communicate(timeout=timeout)
