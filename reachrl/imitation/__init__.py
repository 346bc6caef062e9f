"""Imitation (paper section 2.1): demonstrations of a movement, and the
Gaussian mixture over time and joint velocities whose regression gives the
modulation the dynamical system follows; recorded demonstrations resampled
to the uniform grid the time normalisation starts from."""

from .demos import Demonstrations
from .gmr import GMR, ModulationBasis
from .recording import Recording, ResampleOptions

__all__ = ["GMR", "Demonstrations", "ModulationBasis", "Recording", "ResampleOptions"]
