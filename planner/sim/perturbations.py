"""Plant-only effects the controller does not know about."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..errors import SimulationError


@dataclass(frozen=True)
class BodyScaling:
    """Factors applied to one body's inertial parameters (1 = nominal)."""

    mass: float = 1.0
    com: float = 1.0
    """Scales the COM position in the body frame."""
    inertia: float = 1.0
    """Scales the rotational inertia about the COM."""


@dataclass(frozen=True)
class JointScaling:
    """Factors applied to one joint's spring and rotor (1 = nominal): a flexible joint's
    stiffness, a motor's rotor inertia (armature)."""

    stiffness: float = 1.0
    armature: float = 1.0


@dataclass(frozen=True)
class Impulse:
    """A torque pulse: ``torque`` [N m] on every joint (nv values) during [t, t + duration)."""

    t: float
    torque: tuple[float, ...]
    duration: float = 0.01


@dataclass(frozen=True)
class TorqueNoise:
    """Uniform random torques of peak ``amplitude`` [N m] on ``joints`` during [t0, t1), drawn
    every control sample (seeded)."""

    t0: float
    t1: float
    amplitude: float
    joints: tuple[str, ...] = ()


@dataclass(frozen=True)
class MeasurementNoise:
    """Noise added to the state the controller sees: ``uniform`` (peak values) or ``gaussian``
    (standard deviations), q [rad] and v [rad/s], one value or per joint."""

    kind: str = "uniform"
    q: float | Sequence[float] = 0.0
    v: float | Sequence[float] = 0.0


@dataclass(frozen=True)
class Perturbations:
    """Everything the simulated plant does differently from the controller's model.

    Attributes:
        bodies: scaling of the inertial parameters by body (the name of the joint carrying it).
        joints: scaling of the joints' springs and rotor inertias by joint.
        extra_damping: additional viscous friction by joint [N m s/rad].
        extra_friction: additional Coulomb friction by joint [N m] (tanh-smoothed like the robot's).
        measurement_noise: noise on the measured state.
        impulses, torque_noise: torque disturbances.
        saturation: actuator limits [N m] by actuated joint (default: the robot's effort limits).
        delay: control delay in whole control samples.
    """

    bodies: Mapping[str, BodyScaling] = field(default_factory=dict)
    joints: Mapping[str, JointScaling] = field(default_factory=dict)
    extra_damping: Mapping[str, float] = field(default_factory=dict)
    extra_friction: Mapping[str, float] = field(default_factory=dict)
    measurement_noise: MeasurementNoise | None = None
    impulses: Sequence[Impulse] = ()
    torque_noise: Sequence[TorqueNoise] = ()
    saturation: Mapping[str, float] | None = None
    delay: int = 0

    @classmethod
    def scale_all(cls, mass: float = 1.0, inertia: float = 1.0, joints: Sequence[str] = ()) -> Perturbations:
        """The same scaling of every listed body's mass and inertia."""
        return cls(bodies={j: BodyScaling(mass=mass, inertia=inertia) for j in joints})

    def scaled_model(self, model: pin.Model) -> pin.Model:
        """A copy of the Pinocchio model with the bodies and the rotor inertias scaled."""
        model = model.copy()
        names = list(model.names)
        if self.joints:
            armature = np.array(model.armature, dtype=float)
            for joint, factor in zip(names[1:], self.joint_factors(names[1:])[1], strict=True):
                armature[model.joints[model.getJointId(joint)].idx_v] *= factor
            model.armature = armature
        for joint, scaling in self.bodies.items():
            if joint not in names:
                raise SimulationError(f"perturbation: unknown body (joint) '{joint}'; joints are {names[1:]}")
            j = model.getJointId(joint)
            inertia = model.inertias[j]
            model.inertias[j] = pin.Inertia(
                inertia.mass * scaling.mass, inertia.lever * scaling.com, inertia.inertia * scaling.inertia
            )
        return model

    def joint_factors(self, names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """(stiffness, armature) factors per joint of ``names`` (1 where :attr:`joints` has none)."""
        stiffness, armature = np.ones(len(names)), np.ones(len(names))
        for joint, scaling in self.joints.items():
            if joint not in names:
                raise SimulationError(f"perturbation: unknown joint '{joint}'; joints are {list(names)}")
            i = list(names).index(joint)
            stiffness[i], armature[i] = scaling.stiffness, scaling.armature
        return stiffness, armature

    def per_joint(self, values: Mapping[str, float], names: Sequence[str], what: str) -> np.ndarray:
        out = np.zeros(len(names))
        for joint, value in values.items():
            if joint not in names:
                raise SimulationError(
                    f"perturbation {what}: unknown joint '{joint}'; joints are {list(names)}"
                )
            out[list(names).index(joint)] = value
        return out
