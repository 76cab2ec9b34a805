"""Ctrl-C during a session: raised at once, and not lost if that raise is swallowed."""

from __future__ import annotations

import os
import signal

import pytest

from floorbot.session.loop import SessionContext, interrupt_latch


def test_ctrl_c_in_the_latch_raises_and_is_kept() -> None:
    previous = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt), interrupt_latch() as caught:
        os.kill(os.getpid(), signal.SIGINT)
        signal.pause()  # pragma: no cover - the signal interrupts it
    assert caught == [signal.SIGINT]
    assert signal.getsignal(signal.SIGINT) is previous  # the handler is put back


def test_a_swallowed_ctrl_c_still_ends_the_session_at_the_next_check() -> None:
    ctx = SessionContext(None, None, None, 0.0, None)  # type: ignore[arg-type]
    ctx.check()  # nothing came: goes on
    with interrupt_latch() as ctx.interrupts:
        try:
            os.kill(os.getpid(), signal.SIGINT)
            signal.pause()  # pragma: no cover
        except KeyboardInterrupt:
            pass  # what a finalizer does with it: "Exception ignored"
        with pytest.raises(KeyboardInterrupt):
            ctx.check()
