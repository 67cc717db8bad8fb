"""Controllers with one interface: ``reset(t0, x0)``, ``__call__(t, x) -> u``, and a log."""

from .base import Controller, ControllerLog
from .energy import EnergySwingUp
from .feedforward import FeedforwardReplay, PDFeedforward, Zero
from .geometric_phase import GeometricPhaseIcebot, GeometricPhasePPR
from .lqr import LQR, TVLQR, equilibrium_input, linearization, lqr_gain
from .nmpc import NMPC, NMPCOptions
from .nmpc_sliding_mode import NMPCSlidingMode, NMPCSlidingModeOptions
from .partition import PartitionSwingUp
from .pfl import CollocatedPFL, NonCollocatedPFL, SlidingModeTracker
from .pole_placement import PolePlacement
from .staged import StagedLyapunov
from .two_stage import TwoStageSwingUp


def __getattr__(name: str):
    """``timing_summary`` moved to :mod:`planner.metrics`; this name stays for one release."""
    if name == "timing_summary":
        import warnings

        from ..metrics import timing_summary  # deprecated shim: an old path, not a dependency

        warnings.warn(
            "planner.control.timing_summary moved to planner.metrics.timing_summary",
            DeprecationWarning,
            stacklevel=2,
        )
        return timing_summary
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "LQR",
    "NMPC",
    "TVLQR",
    "CollocatedPFL",
    "Controller",
    "ControllerLog",
    "EnergySwingUp",
    "FeedforwardReplay",
    "GeometricPhaseIcebot",
    "GeometricPhasePPR",
    "NMPCOptions",
    "NMPCSlidingMode",
    "NMPCSlidingModeOptions",
    "NonCollocatedPFL",
    "PDFeedforward",
    "PartitionSwingUp",
    "PolePlacement",
    "SlidingModeTracker",
    "StagedLyapunov",
    "TwoStageSwingUp",
    "Zero",
    "equilibrium_input",
    "linearization",
    "lqr_gain",
]
