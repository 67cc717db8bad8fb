"""Controllers with one interface: ``reset(t0, x0)``, ``__call__(t, x) -> u``, and a log."""

from .base import Controller, ControllerLog
from .energy import EnergySwingUp
from .feedforward import FeedforwardReplay, PDFeedforward, Zero
from .lqr import LQR, TVLQR, equilibrium_input, linearization, lqr_gain
from .nmpc import NMPC, NMPCSlidingMode, timing_summary
from .pfl import CollocatedPFL, NonCollocatedPFL, SlidingModeTracker

__all__ = [
    "LQR",
    "NMPC",
    "NMPCSlidingMode",
    "TVLQR",
    "CollocatedPFL",
    "Controller",
    "ControllerLog",
    "EnergySwingUp",
    "FeedforwardReplay",
    "NonCollocatedPFL",
    "PDFeedforward",
    "SlidingModeTracker",
    "Zero",
    "equilibrium_input",
    "linearization",
    "lqr_gain",
    "timing_summary",
]
