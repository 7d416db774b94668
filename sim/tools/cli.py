"""The ``quadtrack`` command line: ``run``, ``view``, ``render``, ``schema``, ``check``, ``bench``, ``sweep``.

Exit codes: 0 the run is ok, 1 it ended in another status (diverged, interrupted) or a bench check failed,
2 bad input (usage, unreadable or invalid scenario) with a one-line message and no traceback, 141 stdout closed
by its reader (``| head``), quietly.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import socket
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from quadtrack import __version__
from quadtrack.errors import ConfigError
from quadtrack.paths import check_output, same_file

EXIT_OK, EXIT_STATUS, EXIT_INPUT = 0, 1, 2
EXIT_PIPE = 141  # 128 + SIGPIPE: stdout was closed by its reader (quadtrack schema | head)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="quadtrack",
        description="A simulated quadrotor tracks a moving ground vehicle: MuJoCo world, EKF/IMM + prediction "
        "of the car, linear MPC on OSQP, Rerun recordings and a tracking-error benchmark.",
        epilog="Exit codes: 0 ok, 1 the run ended in another status or a check failed, 2 bad input.",
    )
    parser.add_argument("--version", action="version", version=f"quadtrack {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = sub.add_parser("run", help="run one scenario headless", description="Run one scenario headless.")
    run.add_argument("scenario", type=Path, help="scenario YAML file")
    out = run.add_mutually_exclusive_group()
    out.add_argument("--rrd", type=Path, help="where to write the Rerun recording (default: runs/NAME-seedN.rrd)")
    out.add_argument("--no-rrd", action="store_true", help="do not record")
    run.add_argument("--metrics", type=Path, help="write the metrics JSON here")
    run.add_argument("--seed", type=_nonnegative_int, help="override the scenario's seed")
    _overrides(run, "override a scenario value, e.g. --set car.start.speed_mps=2.0 (repeatable)")
    run.add_argument("--quiet", action="store_true", help="print nothing but errors")
    run.add_argument(
        "--camera-images",
        action="store_true",
        help="record the quad's down camera as MuJoCo renders it, at the camera rate (JPEG); a rendered camera "
        "(camera.kind: rendered) records its own pictures, with the marker found and the predicted car, anyway",
    )

    view = sub.add_parser(
        "view",
        help="open a recording in the Rerun viewer (or serve the web viewer with --web)",
        description="Open a recording in the Rerun viewer; on a machine without a display, --web serves rerun's web "
        "viewer and prints the address to open in a browser.",
    )
    view.add_argument("rrd", type=Path)
    view.add_argument("--web", action="store_true", help="serve the web viewer and print its address")
    view.add_argument(
        "--bind", default="127.0.0.1", help="address the web viewer listens on (default 127.0.0.1: this machine only)"
    )
    view.add_argument("--port", type=_positive_int, default=None, help="web viewer port (default: a free one)")

    render = sub.add_parser(
        "render",
        help="render a PNG of a scenario at a time (MuJoCo, offscreen)",
        description="Run a scenario headless up to a time and render the scene then as a PNG (MuJoCo offscreen; "
        "MUJOCO_GL=egl on a machine without a display).",
    )
    render.add_argument("scenario", type=Path, help="scenario YAML file")
    render.add_argument("--time", type=float, default=None, help="seconds into the run (default: the end)")
    render.add_argument("--out", type=Path, required=True, help="PNG file to write")
    _overrides(render, "override a scenario value, e.g. --set car.start.speed_mps=2.0 (repeatable)")

    sub.add_parser(
        "schema",
        help="print the scenario JSON Schema",
        description="Print the JSON Schema of scenario files (docs/scenario.schema.json is this output), for an "
        "editor's completion and checks; it takes no arguments.",
    )

    sub.add_parser(
        "plugins",
        help="list the installed estimators, predictors, controllers and autopilots",
        description="List the plugins a scenario's estimator/predictor/controller/autopilot `kind` can name, by "
        "entry-point group, with the package each comes from (quadtrack's own included).",
    )

    check = sub.add_parser(
        "check",
        help="validate scenario files without running them",
        description="Validate scenario files without running them: each file's problems on one line, every file "
        "checked (a missing one too); exit 2 if any is bad.",
    )
    check.add_argument(
        "scenarios", type=Path, nargs="+", help="scenario YAMLs, or directories of them (subfolders included)"
    )

    bench = sub.add_parser(
        "bench",
        help="run scenario suites and summarize tracking error",
        description="Run each scenario of the suites for N trials (seeds seed..seed+N-1). With --compare FILE.yaml, "
        "once per algorithm combination FILE names, side by side, with a leaderboard; with --results, nothing runs: "
        "earlier results are judged (--check), tabulated (--compare) or exported (--export).",
        epilog="e.g. quadtrack bench scenarios/paper --compare benchmarks/leaderboard.yaml --out bench/leaderboard; "
        "quadtrack bench --compare benchmarks/leaderboard.yaml --results bench/leaderboard; "
        "quadtrack bench --results bench/leaderboard --export runs.parquet",
    )
    bench.add_argument(
        "suites",
        type=Path,
        nargs="*",
        help="directories of scenario YAMLs (subfolders included: `scenarios` is every suite), or files",
    )
    bench.add_argument("--trials", type=_positive_int, default=None, help="trials per scenario (default 5)")
    bench.add_argument(
        "--jobs", type=_positive_int, default=None, help="runs at once (default: all cores / the cluster's CPUs)"
    )
    bench.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output directory (default: bench/, bench/LABEL for another algorithm combination than quadtrack's "
        "default, bench/FILE-stem for a --compare)",
    )
    bench.add_argument(
        "--check",
        type=Path,
        metavar="BASELINE.yaml",
        help="fail (exit 1) below these thresholds; only the scenarios that ran are judged (with --compare: each "
        "combination by its own section, combinations.LABEL, the default by scenarios)",
    )
    bench.add_argument(
        "--require-all",
        action="store_true",
        help="with --check: a scenario the baseline lists that did not run fails too (the CI gate)",
    )
    bench.add_argument(
        "--results",
        type=Path,
        nargs="+",
        metavar="DIR|results.jsonl",
        help="no suites, nothing run: earlier results (a bench's --out or its results.jsonl; a compare's --out: "
        "each OUT/LABEL/results.jsonl) for --check to judge, --compare to tabulate (into --out, default the one "
        "DIR given) or --export",
    )
    bench.add_argument(
        "--compare",
        type=Path,
        metavar="FILE.yaml",
        help="run the suites for each named combination of FILE (combinations: {LABEL: [dotted.key=value, ...]}), "
        "each into OUT/LABEL/ (default OUT: bench/FILE-stem), and write the leaderboard OUT/leaderboard.md "
        "(printed) and .csv: suite x combination, steady RMSE, worst steady max, runs not ok, solve p99",
    )
    bench.add_argument(
        "--export",
        type=Path,
        metavar="FILE.csv|FILE.parquet",
        help="also write every run as a row (flattened dotted columns, e.g. tracking.pos_rmse_steady_m) for pandas; "
        "the suffix picks the format",
    )
    bench.add_argument("--rrd", action="store_true", help="keep a recording of every run")
    bench.add_argument(
        "--no-figures", action="store_true", help="draw no figures (the summary, results and check as ever; CI's gate)"
    )
    bench.add_argument(
        "--force", action="store_true", help="write into a non-empty --out directory that is not a previous bench's"
    )
    bench.add_argument(
        "--variants", action="store_true", help="also run every scenario with each estimator/predictor variant"
    )
    _overrides(bench, "override a value in every scenario (repeatable)")
    bench.add_argument(
        "--address",
        default=None,
        help="run on this Ray cluster (default: $RAY_ADDRESS, else worker processes here); needs the [sweep] extra",
    )
    _run_timeout(bench)

    sweep = sub.add_parser(
        "sweep",
        help="run a grid or random search over scenario settings on Ray",
        description="Run every cell of a sweep SPEC (a grid or random search over dotted scenario keys) on every "
        "scenario and trial it names, as Ray tasks; needs the optional extra: pip install -e '.[sweep]'.",
    )
    sweep.add_argument("spec", type=Path, metavar="SPEC.yaml", help="the sweep: scenarios, trials, grid or random")
    sweep.add_argument("--out", type=Path, default=None, help="output directory (default: bench/sweeps/NAME)")
    sweep.add_argument(
        "--address", default=None, help="join this Ray cluster (default: $RAY_ADDRESS, else start a local Ray)"
    )
    sweep.add_argument("--resume", action="store_true", help="keep OUT/results.jsonl and skip the runs it holds")
    sweep.add_argument(
        "--jobs", type=_positive_int, default=None, help="runs at once (default: all cores / the cluster's CPUs)"
    )
    _run_timeout(sweep)
    return parser


def _overrides(parser: argparse.ArgumentParser, meaning: str) -> None:
    """A verb's repeatable ``--set KEY=VALUE`` (``args.overrides``)."""
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=meaning)


def _run_timeout(parser: argparse.ArgumentParser) -> None:
    """The bench's and the sweep's ``--run-timeout S``."""
    parser.add_argument(
        "--run-timeout",
        type=_positive_float,
        default=None,
        metavar="S",
        help="end a run that makes no progress for S seconds (status error; default 300)",
    )


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 < value < float("inf"):
        raise argparse.ArgumentTypeError("must be a positive number of seconds")
    return value


def _positive_int(text: str) -> int:
    value = _nonnegative_int(text)
    if value == 0:
        raise argparse.ArgumentTypeError("must be a positive integer")
    return value


def _nonnegative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError("must not be negative")
    return value


def _error(message: str) -> int:
    for line in message.splitlines() or [message]:
        print(f"quadtrack: error: {line}", file=sys.stderr)
    return EXIT_INPUT


def run_name(label: str, seed: int, overrides: Sequence[str], algorithm: str = "default") -> str:
    """The default name of a run's outputs: the scenario, the algorithm combination unless it is the default,
    a short hash of any --set overrides (a modified scenario is a different run and must not overwrite the
    unmodified one's files), and the seed."""
    name = label if algorithm == "default" else f"{label}-{algorithm}"
    if not overrides:
        return f"{name}-seed{seed}"
    digest = hashlib.sha1("\n".join(overrides).encode()).hexdigest()[:8]
    return f"{name}-{digest}-seed{seed}"


def cmd_run(args: argparse.Namespace) -> int:
    from quadtrack.loop.closed_loop import finishing, stoppable
    from quadtrack.loop.flight import Flight, Recording
    from quadtrack.loop.metrics import write_json
    from quadtrack.scenario import load_scenario

    scenario = load_scenario(args.scenario, args.overrides, args.seed)
    name = run_name(scenario.label, scenario.seed, args.overrides, scenario.algorithm())
    rrd: Path | None = None
    if not args.no_rrd:
        rrd = args.rrd or Path("runs") / f"{name}.rrd"
        check_output(rrd, "recording", [args.scenario], ".rrd")
    if args.metrics is not None:
        check_output(args.metrics, "metrics", [args.scenario, *([rrd] if rrd else [])])
    if args.camera_images and rrd is None:
        raise ConfigError("needs a recording (drop --no-rrd)", source="--camera-images")
    flight = Flight(scenario, recording=None if rrd is None else Recording(rrd, name, args.camera_images))
    if not args.quiet:
        print(
            f"running {name}: {scenario.duration_s:g} s simulated (Ctrl-C or SIGTERM stops it and keeps the outputs)",
            flush=True,
        )
    with stoppable():
        trace, outcome = flight.run()
    metrics = flight.metrics(trace, outcome, overrides=args.overrides)
    if args.metrics is not None:
        try:
            with finishing():
                write_json(args.metrics, metrics)  # whole or not at all (a temporary file renamed into place)
        except OSError as exc:  # the place changed during the run (removed, full): one line, no traceback
            raise ConfigError(f"cannot write the metrics: {exc.strerror or exc}", source=str(args.metrics)) from None
    if not args.quiet:
        print(summary(metrics, rrd, args.metrics))
    return EXIT_OK if metrics["status"] == "ok" else EXIT_STATUS


def _cm(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f} cm"


def _n(count: int, noun: str) -> str:
    return f"{count} {noun}" + ("" if count == 1 else "s")


def summary(m: dict[str, Any], rrd: Path | None, metrics_path: Path | None) -> str:
    from quadtrack.plugins import fixtures

    tr, es, so, ca = m["tracking"], m["estimation"], m["solver"], m["camera"]
    status = m["status"] + (f" ({m['reason']})" if m["reason"] else "")
    rtf = m["realtime_factor"]
    settle = "never settled" if tr["settle_time_s"] is None else f"settled at {tr['settle_time_s']:.2f} s"
    first = (
        f"{m['scenario']} seed {m['seed']}: {status}; {m['sim_time_s']:.1f} s simulated in "
        f"{m['wall_time_s']:.2f} s ({rtf:.0f}x real time)"
        if rtf
        else f"{m['scenario']} seed {m['seed']}: {status}"
    )
    if m["status"] == "error":  # a crash: its figures (a steady part of a few steps) would mean nothing
        ended = f"  ended       after {m['sim_time_s']:.2f} s simulated, {_n(ca['measurements'], 'frame')} in"
        kept = [f"  recording   {rrd}"] if rrd is not None else []
        kept += [f"  metrics     {metrics_path}"] if metrics_path is not None else []
        return "\n".join([first, ended, *kept])
    lines = [
        first,
        f"  tracking    steady RMSE {_cm(tr['pos_rmse_steady_m'])}, steady max {_cm(tr['pos_err_max_steady_m'])}, "
        f"{settle}, final {_cm(tr['pos_err_final_m'])}",
        f"  estimation  position RMSE {_cm(es['pos_rmse_m'])}; prediction at the horizon RMSE "
        f"{_cm(m['prediction']['pos_rmse_horizon_m'])}",
        f"  solver      {_n(so['solves'], 'solve')}, {so['not_solved']} not solved, "
        f"median {so['solve_ms_median'] or 0:.2f} ms, p99 {so['solve_ms_p99'] or 0:.2f} ms"
        if so["solves"]
        else "  solver      none (the controller solves no problem)",
        f"  camera      {_n(ca['measurements'], 'frame')}, {ca['dropped']} dropped, {ca['rejected']} rejected"
        + (
            ""
            if ca.get("in_view_fraction") is None
            else f"; the car in the picture {100 * ca['in_view_fraction']:.1f} %"
        ),
    ]
    if tr.get("acquired") is False:
        lines.append("  acquired    never: no frame of the car")
    elif (tr.get("acquire_s") or 0.0) > 0.0:  # the car was not in the first picture: the wait for it
        lines.append(f"  acquired    the first frame taken at {tr['acquire_s']:.2f} s")
    lost = tr.get("losses") or 0
    if lost:  # the car lost: how often and how soon it was found again
        again = "" if tr["reacquire_s"] is None else f", the longest reacquired after {tr['reacquire_s']:.2f} s"
        end = "; lost at the end" if tr["lost_at_end"] else ""
        lines.append(f"  lost        {lost} time{'s' if lost != 1 else ''}{again}{end}")
    algorithm = m.get("algorithm")
    if algorithm:  # which plugins flew it, when not quadtrack's defaults
        parts = algorithm["parts"]
        flown = [f"{role} {p['kind']}" + (f" ({p['package']} {p['version']})" if p["package"] and p["package"] !=
                 "quadtrack" else "") for role, p in parts.items()]  # fmt: skip
        if algorithm["label"] != "default":
            lines.insert(1, f"  algorithm   {algorithm['label']}: " + ", ".join(flown))
    la = m.get("landing")
    if la:
        tries = f"{la['attempts']} attempt" + ("s" if la["attempts"] != 1 else "")
        if la["touchdown_time_s"] is None:
            lines.append(f"  landing     failed: {la['reason']} ({tries})")
        else:
            verdict = "landed" if la["success"] else f"failed: {la['reason']}"
            lines.append(
                f"  landing     {verdict}; touchdown at {la['touchdown_time_s']:.2f} s, "
                f"{_cm(la['position_error_m'])} from the pad centre, sinking {la['vertical_speed_mps']:.2f} m/s, "
                f"sideways {la['horizontal_speed_mps']:.2f} m/s, stayed {la['stayed_s']:.1f} s ({tries})"
            )
    for fixture in fixtures():  # a fixture's outcome (its mission's run), in its own words
        section = m.get(fixture.section)
        if section:
            lines.append(f"  {fixture.section:<12}{fixture.summary_line(section)}")
    if rrd is not None:
        lines.append(f"  recording   {rrd}  (quadtrack view {rrd})")
    if metrics_path is not None:
        lines.append(f"  metrics     {metrics_path}")
    return "\n".join(lines)


RRD_MAGIC = (b"RRF0", b"RRF1", b"RRF2")  # the first bytes of a Rerun recording


def _rerun_binary() -> str:
    """The rerun viewer binary itself (its Python wrapper would leave it running when stopped)."""
    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).parent / "rerun"
        if exe.is_file():
            return str(exe)
    except ImportError:
        pass
    return shutil.which("rerun") or "rerun"


def _free_port(host: str) -> int:
    with socket.socket() as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def _has_display() -> bool:
    return not sys.platform.startswith("linux") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def cmd_view(args: argparse.Namespace) -> int:
    path: Path = args.rrd
    if not path.is_file():
        raise ConfigError("no such recording", source=str(path))
    with open(path, "rb") as f:
        if f.read(4) not in RRD_MAGIC:
            raise ConfigError("is not a Rerun recording (.rrd)", source=str(path))
    if not args.web:
        if not _has_display():
            return _error(
                f"no display here (DISPLAY is not set): `quadtrack view --web {path}` serves the web viewer on "
                "127.0.0.1 and prints the address to open"
            )
        return subprocess.call([_rerun_binary(), str(path)])
    host = args.bind
    web, grpc = args.port or _free_port(host), _free_port(host)
    command = [
        _rerun_binary(),
        "--serve-web",
        "--bind",
        host,
        "--web-viewer-port",
        str(web),
        "--port",
        str(grpc),
        str(path),
    ]
    shown = "127.0.0.1" if host in ("0.0.0.0", "::") else host
    url = f"http://{shown}:{web}/?url=rerun%2Bhttp%3A%2F%2F{shown}%3A{grpc}%2Fproxy"
    print(f"{path}: open {url}", flush=True)
    print(f"(listening on {host} only, ports {web} and {grpc}; Ctrl-C stops it)", flush=True)
    from quadtrack.loop.closed_loop import stoppable

    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        with stoppable():  # SIGTERM too stops the server, not only Ctrl-C
            return proc.wait()
    except KeyboardInterrupt:
        return EXIT_OK
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(timeout=10)


def cmd_render(args: argparse.Namespace) -> int:
    from quadtrack.loop.flight import Flight
    from quadtrack.loop.render import render_frame, save_png
    from quadtrack.scenario import load_scenario

    scenario = load_scenario(args.scenario, args.overrides)
    if args.time is not None and not 0.0 <= args.time <= scenario.duration_s:
        raise ConfigError(f"must be within the run, 0 to {scenario.duration_s:g} s", source="--time")
    check_output(args.out, "picture", [args.scenario], ".png")
    dt = 1.0 / scenario.rates_hz.control
    if args.time is not None:
        # run one control step past the time asked for: the last step logged is the one at that time
        step = round(args.time / dt)
        scenario = scenario.model_copy(update={"duration_s": (step + 1) * dt})
    flight = Flight(scenario)
    trace, outcome = flight.run()
    if trace.steps == 0:
        print(f"quadtrack: nothing to render: the run ended before its first step ({outcome.reason})", file=sys.stderr)
        return EXIT_STATUS
    save_png(render_frame(flight.parts.plant.scene, trace, trace.steps - 1), args.out)
    print(f"{args.out}: {scenario.label} at t = {trace.column('t')[trace.steps - 1]:.2f} s ({outcome.status})")
    return EXIT_OK


def cmd_plugins(_: argparse.Namespace) -> int:
    from quadtrack.plugins import listing

    print(listing())
    return EXIT_OK


def cmd_schema(_: argparse.Namespace) -> int:
    from quadtrack.scenario import json_schema

    print(json.dumps(json_schema(), indent=2))
    return EXIT_OK


def cmd_check(args: argparse.Namespace) -> int:
    from quadtrack.paths import suite_files
    from quadtrack.scenario import load_scenario

    failed = 0
    seen: dict[str, Path] = {}
    files: list[Path] = []
    for given in args.scenarios:  # a missing file or an empty folder is one error: the others are still checked
        try:
            files += [f for f in suite_files([given]) if all(not same_file(f, other) for other in files)]
        except ConfigError as exc:
            _error(str(exc))
            failed += 1
    for path in files:
        try:
            scenario = load_scenario(path)
            if scenario.label in seen:  # as bench refuses it: results are grouped by name
                raise ConfigError(
                    f"scenario name {scenario.label!r} is also used by {seen[scenario.label]}",
                    source=str(path),
                    field="name",
                )
        except ConfigError as exc:
            _error(str(exc))
            failed += 1
        else:
            seen[scenario.label] = path
            print(f"{path}: ok ({scenario.label}, {scenario.duration_s:g} s)")
    return EXIT_INPUT if failed else EXIT_OK


def cmd_bench(args: argparse.Namespace) -> int:
    if args.results is None and args.compare is not None:  # the leaderboard's bench: every combination of a file
        from quadtrack.tools.compare import run_compare

        return run_compare(args)
    from quadtrack.tools.bench import run_bench

    return run_bench(args)


def cmd_sweep(args: argparse.Namespace) -> int:
    """``quadtrack sweep``: 0 every run finished without error, 1 a run failed or SIGTERM, 130 Ctrl-C."""
    from quadtrack.tools.sweep import run_sweep

    return run_sweep(args)


COMMANDS = {
    "run": cmd_run,
    "view": cmd_view,
    "render": cmd_render,
    "schema": cmd_schema,
    "plugins": cmd_plugins,
    "check": cmd_check,
    "bench": cmd_bench,
    "sweep": cmd_sweep,
}


def main(argv: Sequence[str] | None = None) -> int:
    """The command line; the exit code. A reader that closes our stdout early (``quadtrack schema | head``) ends
    the command quietly with 141, what a shell reports for ``seq`` or ``git log`` stopped by the closed pipe. The
    current directory is importable, as with ``python -m`` (a plugin module beside the scenario: ``mymod:Cls``)."""
    try:
        here = os.getcwd()
    except OSError:  # a working directory that was removed
        here = ""
    if here and not any(os.path.abspath(p or os.curdir) == here for p in sys.path):
        sys.path.insert(0, here)
    try:
        code = _main(argv)
        sys.stdout.flush()  # a write the pipe refuses fails here, not in the interpreter's exit
    except BrokenPipeError:
        return _stdout_closed()
    except SystemExit as exc:  # argparse: --help, --version, a usage error
        try:
            sys.stdout.flush()
        except BrokenPipeError:
            return _stdout_closed()
        raise exc
    return code


def _stdout_closed() -> int:
    """Python's recipe for a closed stdout: point it at devnull, so that the flush at exit cannot fail again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # no file descriptor (a test's captured stdout)
        pass
    finally:
        os.close(devnull)
    return EXIT_PIPE


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_INPUT
    # The loop's matrices are tiny: BLAS threads only contend with the bench's worker processes.
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    try:
        return COMMANDS[args.command](args)
    except ConfigError as exc:
        return _error(str(exc))
    except KeyboardInterrupt:
        print("quadtrack: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
