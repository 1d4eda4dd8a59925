"""Type stubs of peri._peri, the compiled part of the peri package (see peri/__init__.py)."""

from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

__version__: str

class PeriError(ValueError):
    """Base of every error the model raises."""

class ParameterError(PeriError):
    """A parameter, tolerance or argument outside what is allowed (the message names the
    field, the value and what is allowed)."""

class ModelError(PeriError):
    """The model could not run a design (the message says what to change)."""

Progress = Callable[[int, int], Any]
Designs = Sequence[Design] | Mapping[str, npt.ArrayLike]
Preset = Literal["forward", "left", "right"]
Stat = Literal["nominal", "mean", "p10", "p50", "p90", "sd", "mean-minus-sd", "p-stall"]

class Design:
    """One design: every parameter of the parameter table and its tolerances.

    ``Design()`` is the defaults; ``Design({"feet.mu": 0.3})`` or ``Design(feet__mu=0.3)``
    overrides parameters as ``--set`` does (``tolerance.SECTION.KEY`` for a tolerance such as
    ``"10%"``). Raises ParameterError for a value outside what is allowed."""

    def __init__(self, overrides: Mapping[str, Any] | None = None, **kwargs: Any) -> None: ...
    def replace(self, overrides: Mapping[str, Any] | None = None, **kwargs: Any) -> Design:
        """A copy with some parameters (or tolerances) changed."""
    @staticmethod
    def from_toml(text: str) -> Design:
        """A design from the text of a parameter file."""
    def to_toml(self) -> str:
        """The design as a parameter file; reads back exactly."""
    @staticmethod
    def from_link(text: str) -> Design:
        """The design of a design link (a URL, or the fragment after its #)."""
    def to_link(self, base: str = "http://localhost:8000/") -> str:
        """A design link the window and the page open."""
    def __getitem__(self, key: str) -> float:
        """One numeric parameter's value, by key (``"bellows.stiffness_n_per_m"``)."""
    def values(self) -> dict[str, float]:
        """Every numeric parameter, key → value."""
    def tolerances(self) -> dict[str, str]:
        """Every tolerance, key → its text."""
    def changed(self) -> list[str]:
        """What differs from the defaults, as ``key=value`` overrides."""
    def __eq__(self, other: object) -> bool: ...

def parameters() -> list[dict[str, Any]]:
    """The parameter table: key, section, symbol, words, unit, kind, default, min, max, range,
    doc, range_why of every parameter."""

def gait(design: Design, preset: Preset = "forward") -> dict[str, npt.NDArray[Any]]:
    """Steps 0..=4 of a Table-1 gait as ``peri gait`` prints them (dynamic and kinematic
    front-plate poses)."""

def trace(
    design: Design,
    preset: Preset | None = None,
    phi_l_deg: float | None = None,
    phi_r_deg: float | None = None,
    dt_ms: float = 1.0,
) -> dict[str, npt.NDArray[Any]]:
    """The dynamic model's time series as ``peri trace`` prints them."""

def evaluate(
    designs: Designs,
    base: Design | None = None,
    progress: Progress | None = None,
    threads: int | None = None,
) -> dict[str, Any]:
    """D, ψ, κ of many designs as designed (see peri.evaluate)."""

def robust(
    design: Design,
    samples: int = 256,
    seed: int = 0,
    progress: Progress | None = None,
    threads: int | None = None,
) -> dict[str, Any]:
    """One design as built: distributions of D, ψ, κ and the probabilities of snaps, stalls,
    an open loop and failed runs, as ``peri robust`` gives them."""

def evaluate_robust(
    designs: Designs,
    samples: int = 64,
    seed: int = 0,
    stat: Stat = "mean",
    base: Design | None = None,
    progress: Progress | None = None,
    threads: int | None = None,
) -> dict[str, Any]:
    """Many designs as built, the same sample offsets for each (common random numbers)."""

def pareto(forward_mm: npt.ArrayLike, curvature_per_m: npt.ArrayLike) -> npt.NDArray[np.bool_]:
    """Which designs are Pareto-optimal in (D, κ)."""

def axis_values(
    key: str,
    steps: int,
    range: tuple[float, float] | None = None,
    design: Design | None = None,
) -> npt.NDArray[np.float64]:
    """The values of a map or sweep axis, spaced as ``peri map`` spaces them."""

def map_csv(columns: Mapping[str, Any], as_built: bool) -> str:
    """A map's columns as the CSV text ``peri map --format csv`` prints."""

def render(
    design: Design,
    width: int = 1280,
    height: int = 720,
    preset: Preset | None = None,
    step: int = 4,
    phi_l_deg: float | None = None,
    phi_r_deg: float | None = None,
    camera: Literal["iso", "top", "side"] = "iso",
    ghost: bool = False,
    links: bool = False,
) -> npt.NDArray[np.uint8]:
    """The robot drawn by the headless renderer: an (H, W, 4) RGBA array."""

def figure_svg(name: str, design: Design, width: int | None = None, height: int | None = None) -> str:
    """A figure of ``peri figures`` as SVG text."""

def stats() -> list[str]:
    """The statistic names a batch accepts."""
