"""Type stubs of the dtfel package (see the docstrings in __init__.py)."""

import os
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

Scenario = Union[str, os.PathLike[str], Mapping[str, Any]]

class ConfigError(ValueError):
    """Bad input: the message the command line prints (it names the field)."""

    #: The field the message names, as segments (``("plant", "basis", 1)``
    #: for ``plant.basis[1]``, entries counting from 0); None when it names none.
    path: Optional[Tuple[Union[str, int], ...]]

class Certificate:
    p: npt.NDArray[np.float64]
    residual: float
    def to_dict(self) -> Dict[str, Any]: ...

class SprResult:
    stable: bool
    spectral_radius: float
    positive_real: bool
    strictly_positive_real: bool
    min_re: Optional[float]
    theta_at_min: Optional[float]
    certificate: Optional[Certificate]
    def to_dict(self) -> Dict[str, Any]: ...

class Run:
    summary: Dict[str, Any]
    trace: Dict[str, npt.NDArray[Any]]
    @property
    def outcome(self) -> str: ...
    def to_pandas(self) -> Any: ...

def spr(num: Any, den: Any = ...) -> SprResult: ...
def gains(gains: Sequence[float], d: Union[str, float] = ...) -> Dict[str, Any]: ...
def regions(
    kp: npt.ArrayLike, kd: npt.ArrayLike, d: Union[str, float] = ...
) -> Dict[str, npt.NDArray[np.bool_]]: ...
def design(taps: int, d: Union[str, float] = ..., require: str = ...) -> Dict[str, Any]: ...
def simulate(scenario: Scenario) -> Run: ...
def sweep(
    scenario: Scenario,
    kp: Any,
    kd: Any,
    tol: float = ...,
    channel: Optional[int] = ...,
) -> Dict[str, npt.NDArray[Any]]: ...
def study(
    scenario: Scenario,
    vary: Mapping[str, str],
    samples: Optional[int] = ...,
    seed: int = ...,
    tol: float = ...,
) -> Dict[str, npt.NDArray[Any]]: ...
