"""The `riseguard-supervisor` command: the control-tower daemon and the simulator runs.

It never imports textual, hazards or safetycase (import-linter keeps it so): it runs on the
small control-tower computer. Bad input gives a one-line error naming the option and exit 2;
the codes are device.exit_codes' table, shared with `riseguard` (docs/cli.md).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer

from device.exit_codes import ExitCode
from supervisor.cli_format import fix_flag_help, progress_on_stderr

fix_flag_help()
app = typer.Typer(
    name="riseguard-supervisor",
    help="Runtime supervisor of the sit-to-stand robot: daemon, simulation, verification.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
)


def _fail(message: str) -> NoReturn:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(ExitCode.BAD_INPUT)


def _settings(path: Path | None) -> Any:
    from supervisor.config import SettingsError, SupervisorSettings

    if path is None:
        return SupervisorSettings()
    try:
        return SupervisorSettings.from_toml(path)
    except SettingsError as exc:
        _fail(str(exc))


def _check_sim_backend(backend: str) -> None:
    from supervisor.sim_backends import SIM_BACKENDS

    if backend not in SIM_BACKENDS:
        _fail(f"--backend {backend!r}: expected one of {', '.join(SIM_BACKENDS)}")


def _daemon_settings(path: Path | None) -> Any:
    """The `[daemon]` table of the settings file (defaults without one)."""
    from supervisor.config import DaemonSettings, SettingsError

    try:
        return DaemonSettings() if path is None else DaemonSettings.from_toml(path)
    except SettingsError as exc:
        _fail(str(exc))


def _open_journal(journal: str | None, config_hash: str, backend: str) -> Any:
    """The journal of `--journal` (None without one); a bad URL is one line and exit 2, before
    anything runs."""
    if journal is None:
        return None
    from supervisor.journal import JournalError, journal_url, open_journal

    try:
        return open_journal(journal_url(journal), config_hash=config_hash, backend=backend)
    except JournalError as exc:
        _fail(str(exc))


def _emit(obj: dict[str, Any], out: Path | None, *, echo: bool = True) -> None:
    """The object as indented JSON: written to `out` when given, printed when `echo`."""
    text = json.dumps(obj, indent=2, default=float)
    if out is not None:
        out.write_text(text + "\n", encoding="utf-8")
    if echo:
        typer.echo(text)


@app.command("version")
def version() -> None:
    """Print the software version."""
    from supervisor.version import software_version

    typer.echo(software_version())


@app.command("run")
def run(
    backend: Annotated[
        str, typer.Option(help="sim | pulse-link | pulse-link-emulator | azd | azd-emulator")
    ] = "sim",
    socket: Annotated[
        str, typer.Option(help="Unix socket path")
    ] = "/run/riseguard/supervisor.sock",
    journal: Annotated[
        str | None, typer.Option(help="journal SQLAlchemy URL (default: none)")
    ] = None,
    config: Annotated[Path | None, typer.Option(help="supervisor settings TOML")] = None,
    seat_load_kg: Annotated[float, typer.Option(help="simulated seat load (sim backends)")] = 10.0,
    seed: Annotated[int, typer.Option(help="simulation seed (sim backends)")] = 0,
    serial_port: Annotated[str | None, typer.Option(help="azd: RS-485 serial port")] = None,
    modbus_tcp: Annotated[str | None, typer.Option(help="azd: RTU-over-TCP HOST:PORT")] = None,
    time_scale: Annotated[
        float, typer.Option(help="sim backends: plant seconds per wall second (1–50)")
    ] = 1.0,
) -> None:
    """Run the control-tower daemon until SIGTERM (systemd Type=notify)."""
    from supervisor.authorisation import AuthorisationError
    from supervisor.daemon import BACKENDS, BackendError, run_daemon
    from supervisor.instance import InstanceError
    from supervisor.journal import JournalError, journal_url

    if backend not in BACKENDS:
        _fail(f"--backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    if seat_load_kg < 0:
        _fail("--seat-load-kg: expected a number ≥ 0")
    if not 1.0 <= time_scale <= 50.0:
        _fail(f"--time-scale {time_scale}: expected a number from 1 to 50")
    settings = _settings(config)
    daemon_settings = _daemon_settings(config)
    try:
        run_daemon(
            backend,
            socket,
            None if journal is None else journal_url(journal),
            settings=settings,
            daemon_settings=daemon_settings,
            seed=seed,
            seat_load_kg=seat_load_kg,
            time_scale=time_scale,
            serial_port=serial_port,
            modbus_tcp=modbus_tcp,
        )
    except (AuthorisationError, BackendError, InstanceError, JournalError) as exc:
        _fail(str(exc))


@app.command("simulate")
def simulate(
    cycles: Annotated[int, typer.Option(help="cycles to run (≥ 0)")] = 1,
    load_kg: Annotated[float, typer.Option(help="load on the seat, kg (≥ 0)")] = 10.0,
    speed: Annotated[int, typer.Option(help="speed setting 1..10")] = 5,
    inject: Annotated[
        list[str] | None, typer.Option(help="KIND@SECONDS of simulated time (repeatable)")
    ] = None,
    seed: Annotated[int, typer.Option(help="random seed of the plant")] = 0,
    hold_s: Annotated[float | None, typer.Option(help="hold time in the standing posture")] = None,
    config: Annotated[Path | None, typer.Option(help="supervisor settings TOML")] = None,
    journal: Annotated[str | None, typer.Option(help="journal URL or SQLite path")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    backend: Annotated[str, typer.Option(help="sim | pulse-link-emulator")] = "sim",
    recover: Annotated[
        bool, typer.Option(help="after a stop, run the documented recovery (docs/recovery.md)")
    ] = False,
) -> None:
    """Run cycles under the supervisor against the simulated plant, faster than real time."""
    from supervisor.injection import InjectionError, parse_injection
    from supervisor.simulate import Scenario, SimulationRequest

    if cycles < 0:
        _fail(f"--cycles {cycles}: expected an integer ≥ 0")
    if not 1 <= speed <= 10:
        _fail(f"--speed {speed}: expected an integer setting 1..10")
    if not load_kg >= 0:
        _fail(f"--load-kg {load_kg}: expected a number ≥ 0")
    if hold_s is not None and not hold_s >= 0:
        _fail(f"--hold-s {hold_s}: expected a number ≥ 0")
    try:
        injections = tuple(parse_injection(t) for t in inject or ())
    except InjectionError as exc:
        _fail(str(exc))
    _check_sim_backend(backend)
    settings = _settings(config)
    req = SimulationRequest(
        cycles=cycles,
        load_kg=load_kg,
        speed=speed,
        injections=injections,
        seed=seed,
        hold_s=hold_s,
        recover=recover,
    )
    from supervisor.sim_backends import using

    opened = _open_journal(journal, settings.config_hash(), backend)
    with using(backend):
        scenario = Scenario(req, settings=settings)
        writer = None
        if opened is not None:
            from supervisor.journal import JournalWriter

            writer = JournalWriter(opened)
            scenario.sup.journal = writer
        result = scenario.run().result()
        if writer is not None:
            writer.close()
    if as_json:
        _emit(result, None)
        return
    typer.echo(
        f"{result['cycles_completed']}/{cycles} cycles, final state {result['final_state']}, "
        f"{result['simulated_time_s']:.1f} s simulated in {result['wall_time_s']:.2f} s "
        f"({result['speedup']}×)"
    )
    typer.echo(
        f"max sync error {result['max_sync_error_mm']:.3f} mm, max load "
        + ", ".join(f"{k} {v:.0f} %" for k, v in result["max_load_factor_pct"].items())
        + f", max temperature {result['max_temperature_c']:.1f} °C"
    )
    for f in result["faults"]:
        typer.echo(
            f"  {f['safety_function']} {f['code']} at {f['detected_at_s']:.2f} s: {f['message']}"
        )


@app.command("verify")
def verify(
    runs: Annotated[int, typer.Option(help="fault-injection runs per safety function")] = 20,
    seed: Annotated[int, typer.Option(help="random seed of the campaign")] = 0,
    config: Annotated[Path | None, typer.Option(help="supervisor settings TOML")] = None,
    out: Annotated[Path | None, typer.Option(help="also write the JSON here")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the evidence JSON")] = False,
    backend: Annotated[str, typer.Option(help="sim | pulse-link-emulator")] = "sim",
) -> None:
    """Fault-injection campaign for every safety function; evidence records keyed by SF ID."""
    from supervisor.sim_backends import using
    from supervisor.verify import run_campaign

    if runs < 1:
        _fail(f"--runs {runs}: expected an integer ≥ 1")
    _check_sim_backend(backend)
    settings = _settings(config)
    with using(backend), progress_on_stderr("verification") as report:
        result = run_campaign(runs=runs, seed=seed, settings=settings, progress=report)
    _emit(result, out, echo=as_json)
    if not as_json:
        for rec in result["records"]:
            typer.echo(
                f"{rec['safety_function']:<13} {rec['passes']}/{rec['runs']} passed, worst "
                f"detection {rec['worst_detection_latency_s']} s, reaction "
                f"{rec['worst_reaction_latency_s']} s, "
                f"travel {rec['worst_travel_after_stop_mm']} mm"
            )
        for rec in result["recovery"]:
            typer.echo(
                f"recovery {rec['kind']:<16} {rec['passes']}/{rec['runs']} to the seat, worst "
                f"{rec['worst_time_to_recover_s']} s, worst sync error "
                f"{rec['worst_sync_error_during_recovery_mm']} mm"
            )
    if not result["all_passed"]:
        raise typer.Exit(ExitCode.REFUSED)


@app.command("bus-budget")
def bus_budget(
    baud: Annotated[
        int | None, typer.Option(help="line speed in Bd (default: 115200 and 230400)")
    ] = None,
    response_delay_ms: Annotated[
        float, typer.Option(help="drivers' configured response delay, ms")
    ] = 0.3,
    min_gap_ms: Annotated[
        float, typer.Option(help="floor of the inter-frame gap, ms (Modbus guide: 1.75)")
    ] = 0.0,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
) -> None:
    """Bytes and wire time per 10 ms tick of each backend's schedule (frames, gaps, delays)."""
    from device.drive.bus_schedules import DEFAULT_BAUDS, budgets

    if baud is not None and not 1200 <= baud <= 4_000_000:
        _fail(f"--baud {baud}: expected a line speed from 1200 to 4000000")
    if not 0 <= response_delay_ms <= 100:
        _fail(f"--response-delay-ms {response_delay_ms}: expected 0 to 100")
    if not 0 <= min_gap_ms <= 100:
        _fail(f"--min-gap-ms {min_gap_ms}: expected 0 to 100")
    rows = [
        b
        for rate in ((baud,) if baud is not None else DEFAULT_BAUDS)
        for b in budgets(rate, response_delay_s=response_delay_ms / 1e3, min_gap_s=min_gap_ms / 1e3)
    ]
    if as_json:
        _emit({"ticks": [b.as_dict() for b in rows]}, None)
        return
    typer.echo(f"{'backend':<12} {'baud':>7} {'frames':>6} {'bytes':>6} {'wire ms':>8}  fits 10 ms")
    for b in rows:
        typer.echo(
            f"{b.backend:<12} {b.line.baud:>7} {b.frames:>6} {b.bytes:>6} "
            f"{b.wire_s * 1e3:>8.2f}  {'yes' if b.fits else 'NO'}  ({b.note})"
        )


emulate_app = typer.Typer(
    help="Run an emulator on its own, to poke with your own Modbus or serial tools.",
    no_args_is_help=True,
)
app.add_typer(emulate_app, name="emulate")


def _host_port(text: str, option: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    if not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        _fail(f"{option} {text!r}: expected HOST:PORT")
    return host, int(port)


def _serve_until_signal() -> None:
    """Block until SIGINT or SIGTERM."""
    import signal
    import threading

    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: done.set())
    while not done.wait(0.2):
        pass


@emulate_app.command("azd")
def emulate_azd(
    listen: Annotated[str, typer.Option(help="HOST:PORT to listen on (port 0: any free)")],
    baud: Annotated[
        int | None, typer.Option(help="hold replies for this line speed's wire time (8E1)")
    ] = None,
    seat_load_kg: Annotated[float, typer.Option(help="simulated seat load")] = 10.0,
    seed: Annotated[int, typer.Option(help="simulation seed")] = 0,
) -> None:
    """Three AZD drivers (ids 1–3) and the tower board (id 10), Modbus RTU over TCP."""
    from device.drive.azd_emulator import AzdEmulator
    from device.drive.bus_budget import Line
    from device.drive.simulated import SimulatedPlant

    host, port = _host_port(listen, "--listen")
    if baud is not None and not 1200 <= baud <= 4_000_000:
        _fail(f"--baud {baud}: expected a line speed from 1200 to 4000000")
    plant = SimulatedPlant(seed=seed, seat_load_kg=seat_load_kg)
    line = Line(baud) if baud is not None else None
    try:
        emulator = AzdEmulator(plant=plant, host=host, port=port, line=line).start()
    except RuntimeError as exc:
        _fail(f"--listen {listen}: {exc}")
    typer.echo(f"listening on {host}:{emulator.port} (Modbus RTU over TCP; ids 1-3, tower 10)")
    try:
        _serve_until_signal()
    finally:
        emulator.stop()


@emulate_app.command("motion-controller")
def emulate_motion_controller(
    pty: Annotated[bool, typer.Option("--pty", help="serve on a new pseudo-terminal")] = True,
    lockstep: Annotated[
        bool, typer.Option(help="play each TICK on arrival (virtual time) instead of real time")
    ] = False,
    azd_listen: Annotated[
        str | None, typer.Option(help="also serve the AZD monitor registers on HOST:PORT")
    ] = None,
    seat_load_kg: Annotated[float, typer.Option(help="simulated seat load")] = 10.0,
    seed: Annotated[int, typer.Option(help="simulation seed")] = 0,
) -> None:
    """The pulse-link motion controller on a pty (docs/motion-controller.md); prints its path."""
    from device.drive.azd_emulator import AzdEmulator
    from device.drive.pulse_link_emulator import PulseLinkEmulator
    from device.drive.simulated import SimulatedPlant

    if not pty:
        _fail("--no-pty: the motion-controller emulator serves on a pty only")
    plant = SimulatedPlant(seed=seed, seat_load_kg=seat_load_kg)
    controller = PulseLinkEmulator(plant=plant, lockstep=lockstep).start()
    drivers = None
    try:
        if azd_listen is not None:
            host, port = _host_port(azd_listen, "--azd-listen")
            drivers = AzdEmulator(
                plant=plant, host=host, port=port, external_clock=True, lock=controller.lock
            ).start()
            controller.core.observers.append(drivers)
            typer.echo(f"AZD monitor on {host}:{drivers.port} (Modbus RTU over TCP; ids 1-3)")
        typer.echo(f"pty {controller.port}")
        _serve_until_signal()
    finally:
        controller.stop()
        if drivers is not None:
            drivers.stop()


@app.command("statechart")
def statechart(
    out: Annotated[Path | None, typer.Option(help="write the Markdown here")] = None,
) -> None:
    """Print (or write) the state machine's Mermaid diagram, generated from the machine."""
    from supervisor.statechart import statechart_doc

    text = statechart_doc()
    if out is None:
        sys.stdout.write(text)
    else:
        out.write_text(text, encoding="utf-8")


def main() -> None:
    """Console-script entry point."""
    app()
