"""looming: height above ground and vertical velocity from a downward
camera's optical-flow divergence D = Vz/Z (Ho, de Croon & Chu 2016).

Conventions: height Z in m (> 0), vertical velocity Vz in m/s (< 0
descending), divergence D = Vz/Z in 1/s (< 0 approaching), acceleration in
m/s² (> 0 up, gravity compensated), times in seconds from the data's own
clock. A missing value is ``None`` in a single result and NaN in an array.

- ``Pipeline().process(frame, t)``: the vision chain on one 2-D
  ``numpy.uint8`` frame -> ``Measurement`` (``divergence`` or ``None``).
- ``divergence(path, fps=None)``: ``looming divergence`` on a sequence
  directory, as a dict of arrays.
- ``Ekf(height0, ...).step(t, accel, divergence)`` and
  ``estimate(t, divergence, accel, **options)``: ``looming estimate``.
- ``simulate(scenario)``: ``looming simulate``: traces and summaries.
- ``Autopilot(scenario).on_sample(t, divergence)``: the flight loop a
  scenario flies (estimator, strategy, touchdown) on your own samples.
- ``Simulator(scenario).step(accel)``: the simulator one sample at a time,
  the caller as the pilot; ``looming.env.LandingEnv`` wraps it as a
  Gymnasium-style environment (observation ``[D, dD/dt]``, action the
  acceleration command).

Every error is a ``LoomingError``; bad input is also a ``ValueError``
(``InvalidInputError``), an unreadable file also an ``OSError``
(``FileError``). Messages are the command line's.
"""

from ._looming import (
    BUILTIN_SCENARIOS,
    Autopilot,
    Command,
    Ekf,
    EkfStep,
    FileError,
    InvalidInputError,
    LoomingError,
    Measurement,
    Pipeline,
    Simulator,
    __version__,
    divergence,
    estimate,
    simulate,
)

__all__ = [
    "Autopilot",
    "BUILTIN_SCENARIOS",
    "Command",
    "Ekf",
    "EkfStep",
    "FileError",
    "InvalidInputError",
    "LoomingError",
    "Measurement",
    "Pipeline",
    "Simulator",
    "__version__",
    "divergence",
    "estimate",
    "simulate",
]
