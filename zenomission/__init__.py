"""zenomission: plan, simulate and fly pollutant-patch missions for small AUVs and USVs."""

import os
import sys

__version__ = "0.1.0"

#: The OpenBLAS kernels every zenomission process uses on x86-64 (see _pin_blas_kernel).
BLAS_CORETYPE = "Haswell"


def _pin_blas_kernel() -> None:
    """Have numpy's OpenBLAS use the same kernels on every x86-64 machine with AVX2.

    OpenBLAS picks its kernels by CPU, and they round sums differently in the last bit.
    A mission feeds its fits back into where the vehicle goes, so a last bit becomes
    another flight: the bench's lake polygon_3, flown without the look beside the line,
    took 2740 s with the Haswell kernels and 3284 s with an AVX-512 machine's own. The
    same inputs must give the same log on any machine, and bench on a Dask cluster the
    same report as on one machine. Only before numpy is loaded, and never over a choice
    made in the environment."""
    if "numpy" in sys.modules or "OPENBLAS_CORETYPE" in os.environ:
        return
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            flags = next((line.split() for line in f if line.startswith("flags")), [])
    except OSError:  # not Linux: OpenBLAS chooses
        return
    if "avx2" in flags and "fma" in flags:
        os.environ["OPENBLAS_CORETYPE"] = BLAS_CORETYPE


_pin_blas_kernel()
