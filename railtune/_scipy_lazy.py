"""SciPy entry points imported on first use.

``import scipy.optimize`` costs ~0.4 s, ``scipy.linalg`` ~0.15 s, ``scipy.special`` ~0.03 s; the batched hot
path (sweeps) never needs them, so command start-up should not pay for them. These wrappers forward to
SciPy unchanged.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

__all__ = ["brentq", "minimize_scalar", "minimize", "least_squares", "matrix_balance",
           "solve_continuous_lyapunov", "expm", "eigvals", "eigh", "lfilter", "gammaln", "rgamma",
           "chdtri", "sosfilt", "sosfilt_zi", "bilinear_zpk", "zpk2sos", "sos2zpk", "sosfreqz", "butter",
           "solve_discrete_lyapunov"]


def _lazy(module: str, name: str) -> Callable[..., Any]:
    def forward(*args: Any, **kwargs: Any) -> Any:
        return getattr(importlib.import_module(module), name)(*args, **kwargs)

    forward.__name__ = forward.__qualname__ = name
    forward.__doc__ = f"``{module}.{name}``, imported on first call."
    return forward


brentq = _lazy("scipy.optimize", "brentq")
minimize_scalar = _lazy("scipy.optimize", "minimize_scalar")
minimize = _lazy("scipy.optimize", "minimize")
least_squares = _lazy("scipy.optimize", "least_squares")
matrix_balance = _lazy("scipy.linalg", "matrix_balance")
solve_continuous_lyapunov = _lazy("scipy.linalg", "solve_continuous_lyapunov")
expm = _lazy("scipy.linalg", "expm")
eigvals = _lazy("scipy.linalg", "eigvals")
eigh = _lazy("scipy.linalg", "eigh")
lfilter = _lazy("scipy.signal", "lfilter")
gammaln = _lazy("scipy.special", "gammaln")
rgamma = _lazy("scipy.special", "rgamma")
chdtri = _lazy("scipy.special", "chdtri")
sosfilt = _lazy("scipy.signal", "sosfilt")
sosfilt_zi = _lazy("scipy.signal", "sosfilt_zi")
bilinear_zpk = _lazy("scipy.signal", "bilinear_zpk")
zpk2sos = _lazy("scipy.signal", "zpk2sos")
sos2zpk = _lazy("scipy.signal", "sos2zpk")
butter = _lazy("scipy.signal", "butter")
sosfreqz = _lazy("scipy.signal", "sosfreqz")
solve_discrete_lyapunov = _lazy("scipy.linalg", "solve_discrete_lyapunov")
