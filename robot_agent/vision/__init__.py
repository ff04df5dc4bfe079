"""Light-signal recognition on the robot's camera images (thesis sections 5.6 and 6.3.3).

A HOG + linear-SVM detector finds the signal tower (:mod:`.detector`), a small feed-forward
network gives the probability of each lit/dark lamp combination in one image
(:mod:`.classifier`), and a filter over timestamped frames turns those into ON/OFF/BLINK per
lamp (:mod:`.temporal`); :mod:`.reader` is the I/O-free core of a "read the light" skill. The
model is one small file of package data (:mod:`.model`), trained by
``tools/train_light_model.py`` on images rendered by the simulator's camera; see
``docs/light-signal.md``.

Only numpy and OpenCV at run time; nothing here imports another process's package.

    classifier = LightClassifier()                  # loads the shipped model (a few ms)
    frame = classifier.classify_encoded(image.data) # SimCameraImage.data (JPEG or PNG)
    lights = LampStateFilter()
    lights.add(sim_time, frame)
    lights.estimate().lamps                         # {Lamp.RED: LampState.BLINK, ...}
"""

from robot_agent.vision.classifier import LightClassifier, LightFrame
from robot_agent.vision.detector import TowerDetection, TowerDetector
from robot_agent.vision.hog import Box
from robot_agent.vision.model import LightModel, ModelError, default_model
from robot_agent.vision.patterns import (
    ALL_DARK,
    EXPLORATION_CODES,
    Lamp,
    LampState,
    code_of,
    code_of_specs,
    lamps_of,
    name_of,
)
from robot_agent.vision.reader import CAMERA_RATE_HZ, LightReader, LightVerdict, ReadOutcome
from robot_agent.vision.temporal import LampStateFilter, LightSignal, phase_covered

__all__ = [
    "ALL_DARK",
    "CAMERA_RATE_HZ",
    "EXPLORATION_CODES",
    "Box",
    "Lamp",
    "LampState",
    "LampStateFilter",
    "LightClassifier",
    "LightFrame",
    "LightModel",
    "LightReader",
    "LightSignal",
    "LightVerdict",
    "ModelError",
    "ReadOutcome",
    "TowerDetection",
    "TowerDetector",
    "code_of",
    "code_of_specs",
    "default_model",
    "lamps_of",
    "name_of",
    "phase_covered",
]
