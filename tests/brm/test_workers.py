"""brm.pipeline's worker processes: a background stage that hands part of its work to the other
workers (HandOff) finishes with its jobs' results; a failing job fails the stage."""

import functools
import operator

import pytest

from brm.pipeline import HandOff, _Workers


def own_part(needs):
    """A stage's run: its own part returns two jobs and how to combine them."""
    return HandOff((functools.partial(pow, needs["base"], 10), functools.partial(pow, 3, 2)), operator.add)


def failing_part(needs):
    return HandOff((functools.partial(operator.truediv, 1, 0),), operator.neg)


def plain(needs):
    return needs["base"] * 2


def test_a_hand_off_finishes_with_its_jobs_results():
    with _Workers([]) as workers:
        values, seconds = workers.submit_stage(own_part, {"base": 2}).result(timeout=120)
        assert values == 2**10 + 3**2 and seconds > 0
        assert workers.submit_stage(plain, {"base": 21}).result(timeout=120)[0] == 42


def test_a_failing_job_fails_the_stage():
    with _Workers([]) as workers:
        with pytest.raises(ZeroDivisionError):
            workers.submit_stage(failing_part, {}).result(timeout=120)
