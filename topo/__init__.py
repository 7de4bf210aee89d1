"""topo: topology and kinematics of planar linkage robots.

Load a mechanism, find its loops and count its degrees of freedom:

>>> import topo
>>> m = topo.load("lizard")
>>> len(m.links), len(m.joints), len(topo.find_loops(m)), topo.grubler(m)
(13, 16, 4, 4)
"""

from __future__ import annotations

__version__ = "0.1.0"

from topo.errors import (
    CheckFailedError,
    HardwareError,
    MechanismFileError,
    TopoError,
    UnreachableError,
    UsageError,
)
from topo.loader import load, load_file, load_text
from topo.loops import Loop, find_loops
from topo.model import Actuator, Gait, Joint, JointKind, Link, Mechanism, Point, ServoCalibration
from topo.structure.dof import grubler

__all__ = [
    "__version__", "load", "load_file", "load_text", "find_loops", "Loop", "grubler",
    "Mechanism", "Link", "Joint", "JointKind", "Point", "Actuator", "ServoCalibration", "Gait",
    "TopoError", "MechanismFileError", "UsageError", "UnreachableError", "HardwareError",
    "CheckFailedError",
]
