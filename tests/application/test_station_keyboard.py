"""The keyboard at the master's station: the viewer's keys typed into the station's own
terminal (a pseudo-terminal here), decoded from the terminal's escape sequences, with q to
quit; and the whole two-process set-up driven by it."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest
from loopback import free_port

from telecoop.devices.keyboard import KEY_END, KEY_ENTER, KEY_HOME, KEY_INSERT, KEY_PAGE_UP, KEY_UP
from telecoop.devices.terminal_keys import QUIT, KeyDecoder, TerminalKeys


def test_the_terminals_escape_sequences_are_the_viewers_keys_even_split_across_reads() -> None:
    decoder = KeyDecoder()
    assert decoder.feed(b"\x1b[A\r\x1b[5~") == [KEY_UP, KEY_ENTER, KEY_PAGE_UP]
    assert decoder.feed(b"\x1b[") == [] and decoder.feed(b"2~") == [KEY_INSERT]  # Insert in two reads
    assert decoder.feed(b"x\x1bOHz\x1b[4~q") == [KEY_HOME, KEY_END, QUIT]  # unknown bytes dropped


def test_keys_typed_at_a_terminal_reach_the_device_and_q_asks_to_quit() -> None:
    controller, terminal = os.openpty()
    pressed: list[int] = []
    reader = TerminalKeys(pressed.append, terminal=os.fdopen(terminal, "r"))
    reader.start()
    try:
        os.write(controller, b"\r\x1b[A\x1b[A")
        deadline = time.monotonic() + 5.0
        while len(pressed) < 3 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert pressed == [KEY_ENTER, KEY_UP, KEY_UP] and not reader.quit_requested
        os.write(controller, b"q")
        while not reader.quit_requested and time.monotonic() < deadline:
            time.sleep(0.01)
        assert reader.quit_requested
    finally:
        reader.stop()
        os.close(controller)


def test_a_keyboard_station_without_a_terminal_says_so_in_one_line() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "telecoop.station", "--device", "keyboard", "--first-packet-timeout", "0.5"],
        stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert result.stderr.strip().count("\n") == 0 and "not a terminal" in result.stderr


@pytest.mark.slow
@pytest.mark.network
def test_a_person_at_the_stations_keyboard_drives_the_replica_and_q_ends_the_station() -> None:
    """Two processes: ``telecoop teleop --link`` here, ``python -m telecoop.station --device
    keyboard`` in a pseudo-terminal. Enter (clutch) and Up twice typed at the station move
    the replica's set-point along +x only; q ends the station with its report, and the
    session then ends as the link lost."""
    from click.testing import CliRunner

    from telecoop.cli import main

    port = free_port()
    controller, terminal = os.openpty()
    station = subprocess.Popen(
        [sys.executable, "-m", "telecoop.station", "--device", "keyboard", "--address", f"tcp://127.0.0.1:{port}", "--seconds", "60"],
        stdin=terminal, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    os.close(terminal)

    def type_keys() -> None:
        time.sleep(4.0)  # wall s: both processes started and linked
        os.write(controller, b"\r\x1b[A\x1b[A")
        time.sleep(3.0)  # the handle at 2 cm/s, the replica following x3
        os.write(controller, b"q")

    import threading

    typist = threading.Thread(target=type_keys)
    typist.start()
    try:
        command = ["teleop", "TeleCoop/DrillWood-v1", "--link", f"tcp://127.0.0.1:{port}", "--seconds", "60", "--no-viewer",
                   "--link-timeout", "3"]  # fmt: skip
        result = CliRunner().invoke(main, command)
        typist.join()
        stdout, stderr = station.communicate(timeout=60)
    finally:
        station.kill()
        os.close(controller)
    assert station.returncode == 0, stderr[-2000:]
    assert "q quits" in stdout and "ticks" in stdout.strip().splitlines()[-1]
    assert result.exit_code == 3, result.output  # the link lost once the station quit
    summary = result.output.strip().splitlines()[-1]
    moved = [float(v) for v in summary.split("set-point moved [")[1].split("]")[0].split(",")]
    assert moved[0] > 20.0 and abs(moved[1]) < 5.0 and abs(moved[2]) < 5.0, summary  # mm
