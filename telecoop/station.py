"""The master's side of a real link: the master's station as its own process.

    python -m telecoop.station --device keyboard|spacemouse|forcedimension|haply|scripted
        [--address tcp://127.0.0.1:5757] [--seconds 60] [--passivity none|tdpa|tdpa_er] [--keys FOLDER]
        [--first-packet-timeout 30]

``keyboard`` (the viewer's keys, typed into this terminal: :mod:`telecoop.devices.terminal_keys`)
and ``scripted`` (:class:`telecoop.devices.ScriptedDevice`, the handle held at its centre)
need no hardware, so the two-process set-up can be tried on any machine. Every error
(no replica answering, a device or its SDK missing, a bad address or key, a keyboard
without a terminal) ends the process with one line on stderr and exit code 1. The run
ends after ``--seconds``, at ``q`` (the keyboard) or at Ctrl-C / SIGTERM (exit code 130),
each with its report line.

The replica (an env made with ``action_mode="haptic"`` and
``HapticConfig(remote=LinkEndpoint("replica", ...))``) binds the link and runs the robots;
this process connects, reads the person's device at 1 kHz paced to the wall clock, runs
the master's half of the haptic coupling (the same code as in one process:
:meth:`telecoop_envs.teleop.haptic_coupling.HapticTeleoperation.master_tick`: FIC_SHE,
``K_A F_FB``, the master port's passivity controller), sends the master's state and
renders the replica's fed-back wrench on the device. The master's clock starts at the
first feedback packet, so both sides' tick counts start together. A watchdog
(:class:`ForceGate`): when no valid feedback has arrived for the link's ``watchdog_s``
(0.1 s), the device is sent a zero wrench, the master's own centring spring included, and
then put in its own safe state (``safe_stop()``: a Force Dimension device's forces off and
brakes on, a Haply Inverse3's force held at zero) until the replica is back
(``resume()``); the station prints each change.
"""

from __future__ import annotations

import argparse
import dataclasses
import signal
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from telecoop.link import CurveKeys, LinkEndpoint, keys_from_folder
from telecoop_envs.teleop.channel import ChannelConfig
from telecoop_envs.teleop.haptic_coupling import COMMAND_SIZE, FEEDBACK_SIZE, HapticConfig, HapticTeleoperation
from telecoop_envs.teleop.haptic_tick import FB_WRENCH
from telecoop_envs.teleop.via_point_actions import WorkspaceBounds

TICK_S = 0.001
FIRST_PACKET_TIMEOUT_S = 30.0


class ForceGate:
    """The person's device (a :class:`~telecoop_envs.teleop.person_at_device.MasterSource`)
    as the master's coupling sees it, behind the station's watchdog: open, every wrench goes
    through; :meth:`close` sends one zero wrench, puts the device in its own safe state
    (its ``safe_stop()``, where it has one) and drops every wrench until :meth:`open`
    (which calls the device's ``resume()``)."""

    def __init__(self, device: Any) -> None:
        self.device = device
        self.renders_force = bool(device.renders_force)
        self.is_open = True

    def read(self) -> Any:
        return self.device.read()

    def send_feedback(self, wrench: np.ndarray) -> None:
        if self.is_open:
            self.device.send_feedback(wrench)

    def close(self) -> None:
        if self.is_open:
            self.is_open = False
            self.device.send_feedback(np.zeros(6))
            if hasattr(self.device, "safe_stop"):
                self.device.safe_stop()

    def open(self) -> None:
        if not self.is_open:
            if hasattr(self.device, "resume"):
                self.device.resume()
            self.is_open = True


def master_side(config: HapticConfig, passivity: str = "none") -> HapticTeleoperation:
    """The master's half of the coupling (its replica half is never run here)."""
    haptic = HapticTeleoperation(
        config=config, channel=ChannelConfig(passivity=passivity), arm_index=0,
        workspace=WorkspaceBounds(low=(-1.0, -1.0, -1.0), high=(1.0, 1.0, 1.0)), nominal_rotation=np.eye(3), max_tilt=1.0,
        dt=TICK_S,
    )  # fmt: skip
    haptic.reset(0, np.zeros(3), np.eye(3))
    return haptic


def _watch(link: Any, gate: ForceGate, silent: bool) -> bool:
    """The watchdog's state after this tick's poll (True: the replica is silent), closing
    or opening ``gate`` and saying so on each change."""
    if link.stale == silent:
        return silent
    if link.stale:
        gate.close()
        print(f"replica silent for {link.watchdog_s:g} s: device forces off, device in its safe state", flush=True)
    else:
        gate.open()
        print("replica back: device forces on", flush=True)
    return bool(link.stale)


def run_station(
    device: Any,
    *,
    address: str = "tcp://127.0.0.1:5757",
    seconds: float = 60.0,
    passivity: str = "none",
    keys: CurveKeys | None = None,
    config: HapticConfig | None = None,
    first_packet_timeout_s: float = FIRST_PACKET_TIMEOUT_S,
    quit_requested: Callable[[], bool] = lambda: False,
) -> dict[str, float]:
    """Run the master for ``seconds`` of wall time after the replica's first packet, with
    the person at ``device`` (a :class:`~telecoop_envs.teleop.person_at_device.MasterSource`)
    behind the watchdog's :class:`ForceGate`; TimeoutError when no replica answers within
    ``first_packet_timeout_s``. ``config`` (its ``person`` replaced by the gate) sets the
    master's parameters. The run ends early, between two ticks, when ``quit_requested()``
    is true or at KeyboardInterrupt. Returns what it measured: ticks run, late ticks, the
    largest lag (s), and whether it was interrupted (1.0) or not (0.0)."""
    gate = ForceGate(device)
    haptic = master_side(dataclasses.replace(config or HapticConfig(), person=gate), passivity)
    link = LinkEndpoint.for_address("master", address, command_size=COMMAND_SIZE, feedback_size=FEEDBACK_SIZE, keys=keys)
    try:
        waited = time.monotonic()
        while not link.poll():  # announce ourselves and wait for the replica's first feedback
            link.send(haptic.master_tick(0, np.zeros(FEEDBACK_SIZE)))
            if time.monotonic() - waited > first_packet_timeout_s:
                raise TimeoutError(f"no replica answered at {address} within {first_packet_timeout_s:g} s")
            time.sleep(TICK_S)
        haptic.reset(0, np.zeros(3), np.eye(3))
        if hasattr(device, "connect"):
            device.connect()  # the device's own clock starts with the replica's
        ticks = int(round(seconds / TICK_S))
        late, largest, done, interrupted = 0, 0.0, 0, False
        silent = False
        feedback = np.zeros(FEEDBACK_SIZE)
        start = time.perf_counter()
        try:
            for tick in range(ticks):
                if quit_requested():
                    break
                link.poll()
                feedback[:] = link.held
                silent = _watch(link, gate, silent)
                if silent:  # the watchdog: no force while the replica is quiet
                    feedback[FB_WRENCH : FB_WRENCH + 6] = 0.0
                link.send(haptic.master_tick(tick, feedback))
                done = tick + 1
                lag = time.perf_counter() - (start + done * TICK_S)
                if lag > 0.0:
                    late, largest = late + 1, max(largest, lag)
                else:
                    time.sleep(-lag)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM: the ticks done so far stand
            interrupted = True
        gate.close()  # the device at rest in its safe state before the link closes
        return {"ticks": float(done), "late_ticks": float(late), "largest_lag_s": largest, "interrupted": float(interrupted)}
    finally:
        link.close()


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> None:
    from telecoop.devices import key_help, make_device
    from telecoop.devices.terminal_keys import TerminalKeys

    parser = argparse.ArgumentParser(
        prog="python -m telecoop.station", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--device", choices=["keyboard", "spacemouse", "forcedimension", "haply", "scripted"], default="spacemouse")
    parser.add_argument("--address", default="tcp://127.0.0.1:5757", help="the replica's link address")
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--passivity", choices=["none", "tdpa", "tdpa_er"], default="none")
    parser.add_argument("--keys", default=None, help="a folder with master.key_secret and replica.key (telecoop keys)")
    parser.add_argument("--first-packet-timeout", type=float, default=FIRST_PACKET_TIMEOUT_S, help="s to wait for the replica")
    args = parser.parse_args(argv)
    kwargs = {"dt": TICK_S} if args.device in ("keyboard", "spacemouse", "scripted") else {}
    terminal = None
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        keys = None if args.keys is None else keys_from_folder(args.keys, "master")
        device = make_device(args.device, **kwargs)
        if args.device == "keyboard":
            terminal = TerminalKeys(device.on_key)
            terminal.start()
            print(f"keyboard keys, typed here:\n{key_help('keyboard')}\nq quits", flush=True)
        report = run_station(
            device, address=args.address, seconds=args.seconds, passivity=args.passivity, keys=keys,
            first_packet_timeout_s=args.first_packet_timeout,
            quit_requested=(lambda: terminal.quit_requested) if terminal is not None else (lambda: False),
        )  # fmt: skip
    except (ValueError, ImportError, RuntimeError, TimeoutError, OSError) as exc:
        parser.exit(1, f"{parser.prog}: error: {' '.join(str(exc).split())}\n")
    finally:
        if terminal is not None:
            terminal.stop()
    print(
        f"{report['ticks']:.0f} ticks, {report['late_ticks']:.0f} late (largest lag {1e3 * report['largest_lag_s']:.1f} ms)"
        + ("; interrupted" if report["interrupted"] else "")
    )
    if report["interrupted"]:
        raise SystemExit(130)


if __name__ == "__main__":
    main()
