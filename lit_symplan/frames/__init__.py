"""Frames (how the task reaches the network) and the mechanisms for the residual roll.

Frames: ``World``, ``QueryConditioned``, ``Translation``, ``Reduced`` (paper Sec. 3.2); for
joint angles (the Panda), ``JointWorld`` and the base-yaw reduction ``BaseYaw``.
Mechanisms (paper Sec. 3.4): ``FrameAveraging`` (inference operator), ``SE3Augmentation`` /
``RollAugmentation`` (data); the weight mechanism is ``lit_symplan.models.SO2EquivariantTCN``.
"""
from .augmentation import RollAugmentation, SE3Augmentation
from .averaging import FrameAveraging, roll_average, tile_scene
from .base import Conditioning, Frame
from .base_yaw import BaseYaw, JointWorld
from .equivariance import (
    assert_equivariant,
    equivariance_error,
    motion_with_roll,
    random_task,
    roll_about_query,
    transform_task,
)
from .reduced import Reduced
from .translation import Translation
from .world import QueryConditioned, World

__all__ = ["Conditioning", "Frame", "World", "QueryConditioned", "Translation", "Reduced",
           "JointWorld", "BaseYaw",
           "FrameAveraging", "roll_average", "tile_scene", "SE3Augmentation", "RollAugmentation",
           "assert_equivariant", "equivariance_error", "motion_with_roll", "random_task",
           "roll_about_query", "transform_task"]
