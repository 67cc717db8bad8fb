"""Seeing the motion: the robot's drawn geometry along a trajectory (:mod:`.scene`) and the
self-contained 3-D animation page (:mod:`.html`), GIF and MP4 (:mod:`.video`)."""

from .html import Motion, animation_html, write_animation
from .scene import Obstacle3D, RobotScene, Segment, Visual, robot_scene
from .video import write_video

__all__ = [
    "Motion",
    "Obstacle3D",
    "RobotScene",
    "Segment",
    "Visual",
    "animation_html",
    "robot_scene",
    "write_animation",
    "write_video",
]
