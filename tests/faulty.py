"""Faulty plugins for the fault-injection tests (``tests/test_faults.py``), named by import path
(``controller.kind: faulty:Controller``; the tests put this folder on ``sys.path``, and on ``PYTHONPATH`` for the
processes they start).

``Controller`` is quadtrack's own linear MPC with a fault chosen by its params, from ``at_s`` on, only in the
run of ``seed`` when given (a bench's other trials fly), or one per seed (``by_seed``): ``exit`` (``sys.exit(3)``
in its constructor), ``exit_step`` (``sys.exit(4)`` in ``control()``), ``os_exit`` (``os._exit(5)`` in
``control()``), ``segv`` (SIGSEGV to itself in ``control()``, as a crashing C extension), ``hang``
(``control()`` never returns) and ``ignore_term`` (it also ignores SIGTERM while it hangs). ``slow_ms`` makes
each step that much slower; with ``log``, each step appends ``sim_time wall_time`` to that file (what a test
compares a recording against).
"""

from __future__ import annotations

import os
import signal
import sys
import time
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from quadtrack import builtins

Fault = Literal["none", "exit", "exit_step", "os_exit", "segv", "hang", "ignore_term"]


class Params(BaseModel):
    model_config = ConfigDict(extra="forbid")
    fault: Fault = "none"
    at_s: float = Field(0.2, ge=0.0)
    seed: int | None = None
    by_seed: dict[int, Fault] = Field(default_factory=dict)  # a fault per seed (the others: ``fault``)
    slow_ms: float = Field(0.0, ge=0.0)
    log: str | None = None


class Controller:
    """quadtrack's linear MPC, with a fault."""

    Params = Params

    def __init__(self, context: Any, params: Params) -> None:
        self.p, seed = params, context.scenario.seed
        self.fault = params.by_seed.get(seed, params.fault if params.seed in (None, seed) else "none")
        self.armed = self.fault != "none"
        if self.armed and self.fault == "exit":
            sys.exit(3)
        self.inner = builtins.lmpc(context)
        self.horizon_times = self.inner.horizon_times
        self.log = os.open(params.log, os.O_WRONLY | os.O_CREAT | os.O_APPEND) if params.log else None

    def control(self, state: Any, reference: Any, disturbance: Any = None) -> Any:
        p, fault = self.p, self.fault
        if self.armed and state.t >= p.at_s:
            if fault == "exit_step":
                sys.exit(4)
            if fault == "os_exit":
                os._exit(5)
            if fault == "segv":
                os.kill(os.getpid(), signal.SIGSEGV)
            if fault == "ignore_term":
                signal.signal(signal.SIGTERM, signal.SIG_IGN)
            if fault in ("hang", "ignore_term"):
                while True:
                    time.sleep(0.05)
        if p.slow_ms:
            time.sleep(p.slow_ms / 1e3)
        if self.log is not None:
            os.write(self.log, f"{state.t:.4f} {time.time():.4f}\n".encode())
        return self.inner.control(state, reference, disturbance)

    def reset(self) -> None:
        self.inner.reset()
