"""Motor-test answers to a motor map, on hand-made answers."""

from __future__ import annotations

import itertools

import pytest

from floorbot.calibration.motor_test import (
    AGAIN,
    NOTHING_SEEN,
    READY_QUESTION,
    MotorTestError,
    PortObservation,
    Roll,
    Wheel,
    claimed_by,
    derive_motor_map,
    parse_roll,
    parse_wheel,
    problems,
    roll_question,
    wheel_question,
)
from floorbot.link.codes import PortMapping
from floorbot.link.firmware_settings import SEED_PORT_MAP

FWD, BWD = Roll.FORWARD, Roll.BACKWARD
FL, RL, FR, RR = Wheel.FRONT_LEFT, Wheel.REAR_LEFT, Wheel.FRONT_RIGHT, Wheel.REAR_RIGHT


def seen(wheel: Wheel, roll: Roll) -> PortObservation:
    return PortObservation(wheel, roll)


@pytest.mark.parametrize(
    ("observation", "mapping"),
    [
        (seen(FL, FWD), PortMapping.LEFT),
        (seen(RL, FWD), PortMapping.LEFT),
        (seen(FL, BWD), PortMapping.LEFT_INVERTED),
        (seen(RL, BWD), PortMapping.LEFT_INVERTED),
        (seen(FR, FWD), PortMapping.RIGHT),
        (seen(RR, FWD), PortMapping.RIGHT),
        (seen(FR, BWD), PortMapping.RIGHT_INVERTED),
        (seen(RR, BWD), PortMapping.RIGHT_INVERTED),
        (NOTHING_SEEN, PortMapping.UNUSED),
    ],
)
def test_each_observation_gives_its_ports_mapping(
    observation: PortObservation, mapping: PortMapping
) -> None:
    assert observation.mapping is mapping


def test_seed_002s_wiring_gives_the_seed_map() -> None:
    answers = [seen(FR, FWD), seen(RR, FWD), seen(FL, FWD), seen(RL, FWD)]
    assert derive_motor_map(answers) == SEED_PORT_MAP


def test_a_miswired_robot_gives_its_map() -> None:
    answers = [seen(FL, BWD), seen(FR, FWD), seen(RR, FWD), seen(RL, BWD)]
    assert derive_motor_map(answers) == (
        PortMapping.LEFT_INVERTED,
        PortMapping.RIGHT,
        PortMapping.RIGHT,
        PortMapping.LEFT_INVERTED,
    )


def test_one_port_per_side_is_enough() -> None:
    answers = [NOTHING_SEEN, seen(RR, BWD), NOTHING_SEEN, seen(FL, FWD)]
    assert derive_motor_map(answers) == (
        PortMapping.UNUSED,
        PortMapping.RIGHT_INVERTED,
        PortMapping.UNUSED,
        PortMapping.LEFT,
    )


def test_every_wiring_of_four_wheels_round_trips() -> None:
    # Property over all 24 assignments of wheels to ports and 16 roll patterns: the map's
    # side is the wheel's side and it is inverted exactly where the wheel rolled backward.
    for wheels in itertools.permutations(Wheel):
        for rolls in itertools.product(Roll, repeat=4):
            answers = [PortObservation(w, r) for w, r in zip(wheels, rolls, strict=True)]
            motor_map = derive_motor_map(answers)
            for mapping, wheel, roll in zip(motor_map, wheels, rolls, strict=True):
                assert mapping.is_left == wheel.is_left
                assert mapping.inverted == (roll is Roll.BACKWARD)


def test_a_wheel_given_twice_is_a_problem() -> None:
    answers = [seen(FL, FWD), seen(FR, FWD), seen(FL, BWD), seen(RR, FWD)]
    assert problems(answers) == ["the front-left wheel was given for both M1 and M3"]
    with pytest.raises(MotorTestError) as excinfo:
        derive_motor_map(answers)
    message = str(excinfo.value)
    assert message.startswith("motor test: the front-left wheel was given for both M1 and M3")
    assert "M3: front-left, backward" in message  # the answers are quoted
    assert "run `floorbot motor-test` again" in message


def test_a_side_without_a_port_is_a_problem() -> None:
    answers = [seen(FR, FWD), seen(RR, FWD), NOTHING_SEEN, NOTHING_SEEN]
    assert problems(answers) == ["no port turns a left wheel"]
    with pytest.raises(MotorTestError, match="M3: no wheel, M4: no wheel"):
        derive_motor_map(answers)


def test_no_wheel_at_all_names_both_sides_and_the_duty() -> None:
    with pytest.raises(MotorTestError) as excinfo:
        derive_motor_map([NOTHING_SEEN] * 4)
    message = str(excinfo.value)
    assert "no port turns a left wheel; no port turns a right wheel" in message
    assert "higher --duty" in message


def test_an_answer_for_each_port_is_required() -> None:
    assert problems([seen(FL, FWD)]) == ["expected an answer for each of the 4 ports, got 1"]
    with pytest.raises(MotorTestError, match="got 5"):
        derive_motor_map([NOTHING_SEEN] * 5)


def test_a_roll_goes_with_a_wheel_and_only_then() -> None:
    with pytest.raises(ValueError, match="a roll direction goes with a wheel"):
        PortObservation(FL, None)
    with pytest.raises(ValueError, match="a roll direction goes with a wheel"):
        PortObservation(None, FWD)


def test_claimed_by_finds_the_first_port_with_that_wheel() -> None:
    earlier = [seen(FR, FWD), NOTHING_SEEN, seen(RL, BWD)]
    assert claimed_by(earlier, RL) == 2
    assert claimed_by(earlier, FL) is None
    assert claimed_by(earlier, None) is None  # "none" can be answered for any number


def test_answers_are_parsed_forgivingly_but_strictly() -> None:
    assert parse_wheel(" Front-Left ") is FL
    assert parse_wheel("none") is None
    assert parse_roll("BACKWARD") is BWD
    with pytest.raises(ValueError):
        parse_wheel("left")
    with pytest.raises(ValueError):
        parse_roll("forwards")


def test_questions_name_the_port_and_offer_their_choices() -> None:
    question = wheel_question(2)
    assert question.port == 2 and question.kind == "wheel"
    assert question.text == "M3: which wheel turned?"
    assert question.choices == (
        "front-left",
        "rear-left",
        "front-right",
        "rear-right",
        "none",
        AGAIN,
    )
    roll = roll_question(0, RR)
    assert roll.kind == "roll" and roll.choices == ("forward", "backward")
    assert roll.text.startswith("M1: did the rear-right wheel roll forward or backward")
    assert READY_QUESTION.port is None and READY_QUESTION.choices == ("yes", "no")


def test_observations_describe_themselves_for_the_table() -> None:
    assert seen(RL, BWD).describe() == "rear-left, backward"
    assert NOTHING_SEEN.describe() == "no wheel"
