"""The report's second process: a stage's result, or its exception, comes back."""

import math

import pytest

from exodrake.stages.report_stages import StageInSecondProcess


def test_a_stage_in_the_second_process_returns_its_result():
    assert StageInSecondProcess(math.hypot, 3.0, 4.0).result() == 5.0


def test_a_stage_in_the_second_process_raises_its_exception_here():
    beside = StageInSecondProcess(int, "not a number")
    with pytest.raises(ValueError, match="invalid literal"):
        beside.result()


def test_an_interruption_while_the_second_process_starts_acts_after_the_start():
    import os
    import signal

    from exodrake.stages.report_stages import _interruptions_held

    class Stop(Exception):
        pass

    def stop(signum, frame):
        raise Stop(signum)

    previous = signal.signal(signal.SIGTERM, stop)
    reached_the_end = False
    try:
        with pytest.raises(Stop):
            with _interruptions_held():
                os.kill(os.getpid(), signal.SIGTERM)
                for _ in range(1000):  # a handler runs between bytecodes: it had its chance
                    pass
                reached_the_end = True
        assert reached_the_end
        assert signal.getsignal(signal.SIGTERM) is stop  # the handler is restored
    finally:
        signal.signal(signal.SIGTERM, previous)
