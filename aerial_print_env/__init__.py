"""aerial-print-env: collaborative aerial 3D printing, from a mesh to a fleet print in MuJoCo."""

__version__ = "0.1.0"

from .envs import parallel_env

__all__ = ["__version__", "parallel_env"]
