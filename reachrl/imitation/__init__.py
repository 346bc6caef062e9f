"""Imitation (paper section 2.1): demonstrations of a movement, and the
Gaussian mixture over time and joint velocities whose regression gives the
modulation the dynamical system follows."""

from .demos import Demonstrations
from .gmr import GMR, ModulationBasis

__all__ = ["GMR", "Demonstrations", "ModulationBasis"]
