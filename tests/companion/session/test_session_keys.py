"""The emergency-stop key: ``e`` on the terminal asks the session for an emergency stop;
other keys do nothing; the terminal's mode comes back when the session ends."""

from __future__ import annotations

import os
import termios
import threading
from collections.abc import Iterator

import pytest

from floorbot.session.keys import EmergencyKey
from floorbot.session.loop import SessionControl


@pytest.fixture
def terminal() -> Iterator[tuple[int, int]]:
    """A pseudo-terminal: (the side the user types into, the side the key reads)."""
    user, tty = os.openpty()
    try:
        yield user, tty
    finally:
        os.close(user)
        os.close(tty)


class _Asked:
    """A SessionControl that says when it was asked (so the test waits on an event, not a
    clock)."""

    def __init__(self) -> None:
        self.control = SessionControl()
        self.asked = threading.Event()
        request = self.control.request_estop

        def request_estop(source: str) -> None:
            request(source)
            self.asked.set()

        self.control.request_estop = request_estop  # type: ignore[method-assign]


def test_e_on_the_terminal_asks_for_an_emergency_stop(terminal: tuple[int, int]) -> None:
    user, tty = terminal
    asked = _Asked()
    key = EmergencyKey(asked.control, fd=tty)
    key.start()
    try:
        assert key.active
        os.write(user, b"x q\n")  # other keys: nothing
        os.write(user, b"E")
        assert asked.asked.wait(10.0), "the key was never read"
        assert asked.control.estop_requested
        assert asked.control.estop_source == "the E key in the terminal"
    finally:
        key.close()
    assert not key.active


def test_other_keys_ask_for_nothing(terminal: tuple[int, int]) -> None:
    user, tty = terminal
    asked = _Asked()
    key = EmergencyKey(asked.control, fd=tty)
    key.start()
    os.write(user, b"abc\nq")
    key.close()  # the reader has stopped: whatever it read, it read before this
    assert not asked.control.estop_requested


def test_the_terminal_is_in_cbreak_mode_while_reading_and_restored_after(
    terminal: tuple[int, int],
) -> None:
    _, tty = terminal
    before = termios.tcgetattr(tty)
    assert before[3] & termios.ICANON  # a fresh pty: line mode
    key = EmergencyKey(SessionControl(), fd=tty)
    key.start()
    during = termios.tcgetattr(tty)
    assert not during[3] & termios.ICANON and not during[3] & termios.ECHO  # no Enter needed
    assert during[3] & termios.ISIG  # Ctrl-C still interrupts
    key.close()
    assert termios.tcgetattr(tty) == before


def test_not_a_terminal_reads_nothing() -> None:
    read_end, write_end = os.pipe()
    try:
        control = SessionControl()
        key = EmergencyKey(control, fd=read_end)
        key.start()
        assert not key.active
        os.write(write_end, b"e")
        key.close()
        assert not control.estop_requested
        assert os.read(read_end, 1) == b"e"  # left for whoever reads the input
    finally:
        os.close(read_end)
        os.close(write_end)


def test_an_input_without_a_descriptor_reads_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO("e"))  # no fileno(), like pytest's
    key = EmergencyKey(SessionControl())
    assert not key.on_terminal
    key.start()
    assert not key.active
    key.close()
