"""Type stubs for the Rust extension ``reachrl._core``."""

import numpy as np
from numpy.typing import NDArray

class DynamicalSystem:
    def __init__(
        self,
        alpha: float,
        beta: float,
        dt: float,
        duration: float,
        lower: list[float],
        upper: list[float],
        contact: str = "slide",
    ) -> None: ...
    @property
    def n_samples(self) -> int: ...
    @property
    def dof(self) -> int: ...
    def rollout(
        self,
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
        modulation: NDArray[np.float64],
        mode: str = "ds",
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]: ...

def gamma(t: float, duration: float) -> float: ...
def joint_limit_factor(q: float, qmin: float, qmax: float) -> float: ...
