"""One run from a scenario to its metrics: the one pipeline ``quadtrack run``, the bench and sweep workers and the
Gym env all go through.

    flight = Flight(scenario, recording=Recording(path, name))
    trace, outcome = flight.run()  # or step it yourself: flight.stepper()
    metrics = flight.metrics(trace, outcome)

A ``Flight`` builds the run's parts (``quadtrack.loop.build.build``), its recorder (a Rerun file when asked, with
the rendered camera's own pictures, or the down camera's rendered afresh with ``camera_images``), and computes the
metrics record (``quadtrack.loop.metrics.scenario_metrics``) of what ran.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadtrack.contracts import Autopilot, PartContext
from quadtrack.loop.build import Parts, build
from quadtrack.loop.closed_loop import NullRecorder, Outcome, Recorder, Stepper, Trace
from quadtrack.scenario import Scenario


@dataclass(frozen=True)
class Recording:
    """Where a run is recorded: a Rerun file (``.rrd``) and the recording's name; ``camera_images``: the down
    camera's pictures rendered into it (a rendered camera's own pictures always are)."""

    path: Path
    name: str
    camera_images: bool = False


class Flight:
    """One run of ``scenario``: its parts, its recorder and, once it has run, its metrics.

    ``rng`` seeds the run (default: the scenario's seed); ``autopilot`` replaces the scenario's (a factory of the
    ``quadtrack.contracts.Autopilot`` Protocol, as ``build`` takes it); ``progress`` is called whenever the loop
    hands the recorder rows (at least every second of wall time while the run steps)."""

    def __init__(
        self,
        scenario: Scenario,
        rng: np.random.Generator | None = None,
        *,
        recording: Recording | None = None,
        autopilot: Callable[[PartContext], Autopilot] | None = None,
        progress: Callable[[], None] | None = None,
    ) -> None:
        self.scenario = scenario
        self.parts: Parts = build(scenario, rng, autopilot=autopilot)
        recorder: Recorder = NullRecorder()
        if recording is not None:
            from quadtrack.loop.recording import RerunRecorder

            recorder = RerunRecorder(recording.path, recording.name, image_source=self._pictures(recording))
        self.recorder: Recorder = recorder if progress is None else Progress(recorder, progress)

    def _pictures(self, recording: Recording) -> Any:
        """What draws the down camera's pictures into the recording: a rendered camera's own (its pictures and the
        marker found in them, as they were: no second render), or a renderer of the world's when asked."""
        source = self.parts.plant.pictures()
        images = None if source is None else source.last_picture
        if images is None and recording.camera_images:
            from quadtrack.loop.render import DownCamera

            images = DownCamera(self.parts.plant.world)
        return images

    def run(self) -> tuple[Trace, Outcome]:
        """The closed loop to the scenario's end (``quadtrack.loop.closed_loop.run``) with the scenario's autopilot."""
        return self.parts.run(self.recorder)

    def stepper(self, horizon_times: Any = None, mode_names: Sequence[str] | None = None) -> Stepper:
        """The loop one step at a time, for a policy that flies instead of the autopilot (its horizon's times and
        mode names size the trace; default: the autopilot's)."""
        autopilot = self.parts.autopilot
        times = autopilot.horizon_times if horizon_times is None else horizon_times
        modes = tuple(autopilot.mode_names if mode_names is None else mode_names)
        return Stepper(self.parts.plant, self.parts.config, times, modes, self.recorder)

    def metrics(
        self,
        trace: Trace,
        outcome: Outcome,
        *,
        label: str | None = None,
        seed: int | None = None,
        overrides: Sequence[str] = (),
        algorithm: dict[str, Any] | None = None,
    ) -> dict[str, Any]:
        """The run's metrics record (what ``quadtrack run --metrics`` writes): ``label`` and ``seed`` default to
        the scenario's, ``algorithm`` (the record of what flew) to that of the parts built."""
        from quadtrack.loop.metrics import scenario_metrics

        s = self.scenario
        record = self.parts.algorithm if algorithm is None else algorithm
        return scenario_metrics(
            s, trace, outcome, s.label if label is None else label, s.seed if seed is None else seed, overrides, record
        ).to_dict()


class Progress:
    """A recorder that calls ``beat`` whenever the loop hands it rows, then passes everything on to ``inner``."""

    def __init__(self, inner: Recorder, beat: Callable[[], None]) -> None:
        self.inner, self.beat = inner, beat

    @property
    def wants_images(self) -> bool:
        return bool(self.inner.wants_images)

    def begin(self, trace: Any, scene: Any, duration_s: float) -> None:
        self.beat()
        self.inner.begin(trace, scene, duration_s)

    def image(self, t: float) -> None:
        self.inner.image(t)

    def write(self, trace: Any, start: int, stop: int) -> None:
        self.beat()
        self.inner.write(trace, start, stop)

    def end(self, trace: Any, outcome: Any) -> None:
        self.beat()
        self.inner.end(trace, outcome)
