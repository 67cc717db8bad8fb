"""Flexible joints (book section 2.1.4, (2.43)): a motor that drives its link through a spring.

An actuated revolute joint ``J`` made flexible becomes two joints in series on the same axis:

- ``J`` itself, now the **motor**: its coordinate is the motor angle theta [rad], its torque the
  motor's, its limits the joint's, and its armature the rotor inertia J_m [kg m^2] (the rotor's
  kinetic energy J_m theta'^2 / 2, as in (2.43) and the usual reduced model of a flexible-joint
  arm, which leaves out the rotor's share of the links' rotation); it carries a massless frame
  ``J_rotor``;
- ``J_spring``, **passive**: its coordinate is the spring's deflection delta = q_link - theta
  [rad], with the joint's stiffness k [N m/rad] (and damping [N m s/rad]) about delta = 0; the
  link that ``J`` carried hangs from it.

The link's angle is theta + delta. With (q1, theta1) = (theta + delta, theta) this is (2.43)
exactly: M = diag(I, J_m), the spring's k (q1 - theta1) between link and motor, the torque on the
motor. The robot stays a URDF (the rotor and the spring are written into it), so the OCP, the
checks and the closed loop take it as any other robot; a motor angle is one more state.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, replace

import pinocchio as pin

from ..errors import RobotError
from ..robot import JointProperties, Robot


@dataclass(frozen=True)
class FlexibleJoint:
    """The elastic transmission of one actuated joint."""

    rotor_inertia: float
    """J_m: the motor's rotor inertia about its axis, reflected to the joint [kg m^2] (> 0)."""
    stiffness: float
    """k: the spring between motor and link [N m/rad] (> 0)."""
    damping: float = 0.0
    """Viscous damping of the spring's deflection [N m s/rad] (>= 0)."""

    def checked(self, joint: str) -> FlexibleJoint:
        for field, value, positive in (
            ("rotor_inertia", self.rotor_inertia, True),
            ("stiffness", self.stiffness, True),
            ("damping", self.damping, False),
        ):
            if not (value > 0 if positive else value >= 0):
                relation = "> 0" if positive else ">= 0"
                raise RobotError(f"flexible joint '{joint}': {field} = {value!r}, expected {relation}")
        return self


def spring_joint(joint: str) -> str:
    """The name of the passive spring joint that :func:`with_flexible_joints` puts after ``joint``."""
    return f"{joint}_spring"


def _split(root: ET.Element, joint: ET.Element) -> None:
    """``joint`` -> motor joint to a massless rotor frame, then the spring joint to its child."""
    name = joint.get("name")
    child = joint.find("child")
    axis = joint.find("axis")
    rotor = f"{name}_rotor"
    spring = ET.Element("joint", {"name": spring_joint(name), "type": "revolute"})
    ET.SubElement(spring, "parent", {"link": rotor})
    ET.SubElement(spring, "child", {"link": child.get("link")})
    ET.SubElement(spring, "origin", {"xyz": "0 0 0", "rpy": "0 0 0"})
    ET.SubElement(spring, "axis", {"xyz": axis.get("xyz") if axis is not None else "1 0 0"})
    ET.SubElement(spring, "limit", {"effort": "0", "velocity": "0"})  # no lower, upper: no limit
    child.set("link", rotor)
    index = list(root).index(joint)
    root.insert(index + 1, ET.Element("link", {"name": rotor}))
    root.insert(index + 2, spring)


def with_flexible_joints(robot: Robot, joints: Mapping[str, FlexibleJoint]) -> Robot:
    """``robot`` with each joint of ``joints`` made flexible (see the module docstring).

    Each must be an actuated revolute joint of the robot; the robot must have no locked joints.
    The other joints keep their options; the motor keeps the joint's limits and passive forces,
    with the rotor inertia as its armature.

    Raises:
        RobotError: an unknown, passive or prismatic joint, a spring joint's or rotor link's
            name taken, an invalid value, a locked robot.
    """
    if robot.locked_joints:
        raise RobotError("with_flexible_joints: make joints flexible before locking any")
    if not joints:
        return robot
    revolute = dict(zip(robot.joint_names, robot.revolute.tolist(), strict=True))
    specs = {}
    for name, spec in joints.items():
        if name not in robot.joint_names:
            raise RobotError(f"flexible joint '{name}': unknown joint; joints are {robot.joint_names}")
        if name not in robot.actuated:
            raise RobotError(
                f"flexible joint '{name}': expected an actuated joint (the motor drives the spring); "
                f"actuated are {robot.actuated}"
            )
        if not revolute[name]:
            raise RobotError(f"flexible joint '{name}': expected a revolute joint")
        if spring_joint(name) in robot.joint_names:
            raise RobotError(f"flexible joint '{name}': the robot already has a joint '{spring_joint(name)}'")
        specs[name] = spec.checked(name)
    # comments kept: they name the sources of the built-in robots
    root = ET.fromstring(robot.urdf_xml, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True)))
    links = {link.get("name") for link in root.findall("link")}
    for name in specs:
        if f"{name}_rotor" in links:
            raise RobotError(f"flexible joint '{name}': the robot already has a link '{name}_rotor'")
    for joint in root.findall("joint"):  # not the <joint> references of <transmission>
        if joint.get("name") in specs:
            _split(root, joint)
    urdf_xml = ET.tostring(root, encoding="unicode")
    model = pin.buildModelFromXML(urdf_xml)
    properties: dict[str, JointProperties] = dict(robot.joints)
    for name, spec in specs.items():
        properties[name] = replace(properties[name], armature=spec.rotor_inertia)
        properties[spring_joint(name)] = JointProperties(stiffness=spec.stiffness, damping=spec.damping)
    return Robot(
        name=robot.name,
        urdf_xml=urdf_xml,
        model=model,
        actuated=robot.actuated,
        joints=properties,
        gravity=robot.gravity,
        limit_notes=_notes(robot),
        source_dir=robot.source_dir,
    )


def _notes(robot: Robot) -> dict[str, str]:
    """The robot's limit notes by joint (each line starts with its joint's name)."""
    return {line.split(":", 1)[0]: line for line in robot.limit_notes}


__all__ = ["FlexibleJoint", "spring_joint", "with_flexible_joints"]
