import numpy as np

from deixis.frame import Box
from deixis.perception.association import associate, box_overlap
from deixis.perception.types import Detections, HandDetection, PersonDetection


def test_wrist_match_sets_person_and_handedness():
    people = (
        PersonDetection(Box(0, 0, 200, 400), 0.9, {"left_wrist": np.array([150.0, 200]), "right_wrist": np.array([40.0, 210])},
                        {"left_wrist": 0.9, "right_wrist": 0.9}),
        PersonDetection(Box(300, 0, 500, 400), 0.9, {"left_wrist": np.array([450.0, 200]), "right_wrist": np.array([340.0, 200])},
                        {"left_wrist": 0.9, "right_wrist": 0.9}),
    )
    lm = np.zeros((21, 2))
    lm[0] = [345.0, 205]
    hands = (HandDetection(Box(330, 150, 370, 200), 0.9, "left", lm), HandDetection(Box(130, 170, 170, 210), 0.9))
    out = associate(Detections(hands, people))
    assert out.hands[0].person == 1 and out.hands[0].handedness == "right"
    assert out.hands[1].person == 0 and out.hands[1].handedness == "left"


def test_box_fallback_and_none():
    people = (PersonDetection(Box(0, 0, 100, 100), 0.9),)
    hands = (HandDetection(Box(10, 10, 20, 20), 0.9), HandDetection(Box(500, 500, 520, 520), 0.9))
    out = associate(Detections(hands, people))
    assert out.hands[0].person == 0 and out.hands[1].person is None
    assert box_overlap(Box(0, 0, 10, 10), Box(5, 0, 100, 100)) == 0.5
    assert associate(Detections(hands, ())).hands[0].person is None
