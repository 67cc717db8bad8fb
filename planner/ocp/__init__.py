"""Optimal control: the continuous problem, its transcriptions, NLP solvers, mesh refinement."""

from .nlp import NLPResult, Solver, SolverSettings
from .problem import OCP, Constraint
from .transcription import (
    Collocation,
    Discretization,
    HermiteSimpson,
    MultipleShooting,
    Transcription,
    make_transcription,
)

__all__ = [
    "OCP",
    "Collocation",
    "Constraint",
    "Discretization",
    "HermiteSimpson",
    "MultipleShooting",
    "NLPResult",
    "Solver",
    "SolverSettings",
    "Transcription",
    "make_transcription",
]
