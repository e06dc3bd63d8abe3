"""Type stubs of the native module looming._looming (re-exported by looming).

Units: height m (> 0), velocity m/s (< 0 descending), divergence D = Vz/Z
1/s (< 0 approaching), acceleration m/s² (> 0 up, gravity compensated),
time s. Missing values: None in single results, NaN in arrays.
"""

import os
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
BUILTIN_SCENARIOS: List[str]

class LoomingError(Exception):
    """Base class of every error raised by looming (the CLI's message)."""

class InvalidInputError(LoomingError, ValueError):
    """Bad data or settings (also a ValueError)."""

class FileError(LoomingError, OSError):
    """A file or folder that cannot be read (also an OSError)."""

class Measurement:
    """What the vision chain measured on one frame."""

    @property
    def divergence(self) -> Optional[float]:
        """Raw divergence of this frame pair (1/s), None when not measured."""
    @property
    def corners(self) -> int:
        """Corners detected in the previous frame (the ones tracked)."""
    @property
    def tracked(self) -> int:
        """Of those, how many survived tracking and the forward-backward check."""
    @property
    def quality(self) -> str:
        """Why there is or is not a divergence: "good", "first frame", ..."""
    @property
    def t(self) -> float:
        """Time of this frame (s)."""
    @property
    def dt(self) -> float:
        """Time since the previous frame (s); 0 on the first frame."""

class Pipeline:
    """The per-frame vision chain: FAST corners, pyramidal Lucas-Kanade, divergence.

    ``Pipeline()`` has the CLI's settings; keyword arguments change fields of
    the vision crate's PipelineConfig, nested as in a scenario file, e.g.
    ``Pipeline(min_tracks=10, lk={"window_size": 15})``.
    """

    def __init__(self, **config: Any) -> None: ...
    @property
    def config(self) -> Dict[str, Any]:
        """The settings, in the shape of the constructor's keyword arguments."""
    def process(self, frame: npt.NDArray[np.uint8], t: float) -> Measurement:
        """Processes one 2-D uint8 frame (height x width) taken at ``t`` s.

        Any strides are accepted; C-contiguous frames and row-strided crops
        are read in place. ``t`` must increase strictly and the size stay the
        same. Raises TypeError for another dtype, ValueError for another
        number of dimensions, InvalidInputError for a bad time or size.
        """
    def reset(self) -> None:
        """Starts a new sequence (another frame size allowed), keeping the buffers."""

class EkfStep:
    """The result of one estimator step."""

    @property
    def t(self) -> float: ...
    @property
    def height(self) -> float:
        """Height estimate (m)."""
    @property
    def velocity(self) -> float:
        """Vertical velocity estimate (m/s, < 0 descending)."""
    @property
    def innovation(self) -> Optional[float]:
        """Measured minus predicted divergence (1/s); None without a measurement."""
    @property
    def innovation_var(self) -> Optional[float]:
        """Variance of the innovation (1/s²); None without a measurement."""
    @property
    def var_height(self) -> float: ...
    @property
    def cov_height_velocity(self) -> float: ...
    @property
    def var_velocity(self) -> float: ...
    @property
    def accel_bias(self) -> Optional[float]:
        """The bias filters only: the acceleration bias estimate (m/s²)."""
    @property
    def rejected(self) -> Optional[bool]:
        """With ``gate``: whether this step's measurement was rejected."""
    @property
    def covariance(self) -> npt.NDArray[np.float64]:
        """The 2x2 covariance of [height, velocity]."""

class Ekf:
    """The estimator of ``looming estimate``, one sample at a time.

    ``filter="ekf"`` is exactly the paper's EKF (Eqs. 7-13): the first step
    updates without prediction; every later step predicts from the previous
    time with the previous step's acceleration held, then updates.
    """

    def __init__(
        self,
        height0: float,
        velocity0: float = 0.0,
        var_height0: float = 4.0,
        var_velocity0: float = 1.0,
        q: float = 0.01,
        r: float = 1e-4,
        *,
        filter: str = "ekf",
        height_floor: Optional[float] = None,
        var_bias0: float = 0.01,
        bias_noise: float = 1e-4,
        update_iterations: int = 1,
        gate: Optional[float] = None,
    ) -> None: ...
    def step(self, t: float, accel: float, divergence: Optional[float] = None) -> EkfStep:
        """One step: time ``t`` (s), acceleration commanded from ``t`` until the
        next step (m/s²), divergence measured at ``t`` (1/s; None or NaN = none)."""
    @property
    def height(self) -> float: ...
    @property
    def velocity(self) -> float: ...

def estimate(
    t: npt.ArrayLike,
    divergence: npt.ArrayLike,
    accel: npt.ArrayLike,
    *,
    filter: str = "ekf",
    height0: float = 2.0,
    velocity0: float = 0.0,
    var_height0: float = 4.0,
    var_velocity0: float = 1.0,
    q: float = 0.01,
    r: float = 1e-4,
    height_floor: Optional[float] = None,
    var_bias0: float = 0.01,
    bias_noise: float = 1e-4,
    update_iterations: int = 1,
    gate: Optional[float] = None,
) -> Dict[str, npt.NDArray[np.float64]]:
    """``looming estimate`` over arrays (divergence NaN = no measurement).

    Returns t, height, velocity, innovation (NaN without a measurement),
    var_height, cov_height_velocity, var_velocity (and accel_bias for the
    bias filters, rejected (1.0 where the gate rejected the measurement)
    with ``gate``, the CLI's ``--gate NIS``); errors name the 0-based row.
    """

def divergence(
    path: Union[str, os.PathLike[str]], fps: Optional[float] = None
) -> Dict[str, npt.NDArray[Any]]:
    """``looming divergence`` on a sequence directory or a video file.

    Returns t, divergence, divergence_filtered (NaN when not measured),
    corners, tracked (int64), quality (str), dt and, with ground truth,
    divergence_true; the same numbers as the CLI bit for bit.
    """

class Command:
    """One sample's command (m/s², > 0 up) and estimate."""

    t: float
    accel: float
    height_ref: Optional[float]
    phase: str
    divergence: Optional[float]
    divergence_used: bool
    height: float
    velocity: float
    var_height: float
    var_velocity: float

class Autopilot:
    """The flight loop of a scenario (estimator, strategy, touchdown,
    low-pass) on your own samples."""

    def __init__(self, scenario: str) -> None: ...
    def on_sample(self, t: float, divergence: Optional[float] = None) -> Command: ...

class Simulator:
    """The simulator one sample at a time, the caller as the pilot: each
    ``step(accel)`` holds the command (m/s², > 0 up) for one sample period
    and then measures the divergence with the scenario's sensor."""

    def __init__(self, scenario: str, seed: Optional[int] = None) -> None: ...
    def reset(self, seed: Optional[int] = None) -> None: ...
    def step(self, accel: float) -> None: ...
    @property
    def t(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def divergence(self) -> Optional[float]: ...
    @property
    def height(self) -> float: ...
    @property
    def velocity(self) -> float: ...
    @property
    def touchdown(self) -> Optional[Tuple[float, float]]: ...
    @property
    def duration(self) -> float: ...

def simulate(scenario: str) -> Dict[str, Any]:
    """``looming simulate``: a built-in name, a TOML file path or TOML text.

    Returns {"scenario", "description", "runs": [{"name", "summary", "trace"}]}
    where summary has summary.json's fields and trace trace.csv's columns as
    arrays (NaN for empty cells, phase as str).
    """
