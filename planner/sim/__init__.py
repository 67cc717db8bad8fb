"""Closed-loop simulation on the numeric Pinocchio plant."""

from .compiled import simulate_batch
from .perturbations import BodyScaling, Impulse, JointScaling, MeasurementNoise, Perturbations, TorqueNoise
from .plant import Plant
from .simulate import SimulationResult, energy_drift, simulate

__all__ = [
    "BodyScaling",
    "Impulse",
    "JointScaling",
    "MeasurementNoise",
    "Perturbations",
    "Plant",
    "SimulationResult",
    "TorqueNoise",
    "energy_drift",
    "simulate",
    "simulate_batch",
]
