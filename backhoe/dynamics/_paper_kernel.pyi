"""Types of the compiled loop of method ``paper`` (_paper_kernel.c, an optional extension), for mypy.

Both functions write their result into their last argument (C-contiguous
float64, one row per state) and return None; the array layouts are in the
comment at the top of _paper_kernel.c.
"""

import numpy as np

def tau(half_tan: np.ndarray, v: np.ndarray, a: np.ndarray, force: np.ndarray, relative: np.ndarray,
        load: np.ndarray, velocity: np.ndarray, tau: np.ndarray, /) -> None: ...
def mass_matrix(half_tan: np.ndarray, relative: np.ndarray, m: np.ndarray, /) -> None: ...
