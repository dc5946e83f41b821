"""mjfinger: a MuJoCo model of the human index finger after Brook et al. (1995).

Data flow: trajectory -> inverse dynamics (joint moments) -> tendon forces
(static optimisation) -> joint reactions -> replay, plots, video.
"""

import os as _os

# Off-screen rendering: MuJoCo picks its OpenGL backend when it is first imported, so
# choose EGL (GPU, or Mesa's software EGL on a CPU machine) before anything imports it.
# mjfinger.output.render falls back to OSMesa in a child process when EGL cannot start.
_os.environ.setdefault("MUJOCO_GL", "egl")
if _os.environ["MUJOCO_GL"] in ("egl", "osmesa"):
    _os.environ.setdefault("PYOPENGL_PLATFORM", _os.environ["MUJOCO_GL"])

__version__ = "0.1.0"

JOINTS = ("mp_flex", "mp_add", "pip", "dip")
"""Joint names, in qpos order; the paper's phi_1, theta, phi_2, phi_3."""

TENDONS = ("TE", "ES", "RB", "UB", "FDS", "FDP", "EC", "EI", "RI", "UI", "LU")
"""Tendon names, paper Table 1; also the MuJoCo tendon and actuator names."""

TENDON_INDEX = {t: i for i, t in enumerate(TENDONS)}
"""Tendon name -> column of every (..., 11) tendon array: the one index map."""

MUSCLES = ("FDS", "FDP", "EC", "EI", "RI", "UI", "LU")
"""The seven tendons driven by a muscle with a PCSA (enter the cost, eq. 17)."""

BANDS = ("TE", "ES", "RB", "UB")
"""Extensor-mechanism bands: tensions set by eq. (14), no muscle of their own."""


_API = ("run", "capability", "moment_arms", "Run")


def __getattr__(name: str):
    """mjfinger.run, mjfinger.capability, mjfinger.moment_arms and mjfinger.Run, from the
    facade mjfinger.api, imported on first use: `import mjfinger` stays light."""
    if name in _API:
        from mjfinger import api

        return getattr(api, name)
    raise AttributeError(f"module 'mjfinger' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(list(globals()) + list(_API))
