from typing import Any, Dict, Mapping, Optional

import numpy.typing as npt

def study(
    scenario: Any,
    vary: Mapping[str, str],
    samples: Optional[int] = ...,
    seed: int = ...,
    tol: float = ...,
    client: Any = ...,
    shards: Optional[int] = ...,
) -> Dict[str, npt.NDArray[Any]]: ...
