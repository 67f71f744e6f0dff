"""The case: a validated, frozen description of one simulation (``docs/cases.md``).

A case is read from TOML (or a dict, or the name of an embedded case), validated table by
table with pydantic models that forbid unknown keys, and kept together with the raw dict it came
from, so that ``with_updates`` and ``--set`` overrides validate the whole case again.

Every error is a :class:`ttbs.errors.CaseError` whose message starts with the dotted key.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Iterable, Mapping
from copy import deepcopy
from importlib import resources
from pathlib import Path
from types import UnionType
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import numpy as np
import tomli_w
from numpy.typing import NDArray
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from ttbs.errors import CaseError
from ttbs.library.vehicles import VEHICLES, library_vehicle

FloatArray = NDArray[np.float64]

G_ACC = 9.81
"""Gravitational acceleration (m/s^2) used throughout, as ``docs/cases.md`` fixes it."""


MAX_VEHICLES = 1000
"""Most vehicles of a train (all ``count`` together)."""
MAX_STEPS = 100_000_000
"""Most fine steps of a run."""
MIN_STEPS = 10
"""Fewest fine steps of a run: fewer resolve nothing (the train passes within a step)."""
MAX_DOFS = 5_000_000
"""Most DOFs of a generated model, estimated from the case before it is built."""
MAX_PROBES = 10_000
"""Most probes of a run."""
MAX_IRREGULARITY_POINTS = 20_000_000
"""Most grid points of a sampled PSD profile (about 100 bytes each)."""

MAX_MAGNITUDE = 1e15
"""Largest magnitude of any number of a case: far beyond every physical value of the schema
(the stiffest key, ``contact.penalty``, is 1e11 by default), small enough that the products
of assembly and eigen-analysis stay far from overflow."""


def _kind_error(ann: Any, value: Any) -> str | None:
    """Why ``value`` does not have the type ``ann`` asks for, strictly (``true`` is not a
    number, ``"1e-3"`` not a number, ``"yes"`` not a boolean, ``3`` not a string), with the
    location inside it (``[2]: ...``); None when it has, or when pydantic judges the rest."""
    origin = get_origin(ann)
    if origin is Annotated:
        return _kind_error(get_args(ann)[0], value)
    if origin in (Union, UnionType):
        errors = [_kind_error(a, value) for a in get_args(ann) if a is not type(None)]
        if value is None or any(e is None for e in errors):
            return None
        head, tail = "input should be ", f" (got {_short(value)})"
        if all(e is not None and e.startswith(head) and e.endswith(tail) for e in errors):
            # every member's own wish: "an integer or 'auto'", not the first member's alone
            wishes = [e[len(head):-len(tail)] for e in errors if e is not None]
            return head + " or ".join(dict.fromkeys(wishes)) + tail
        return errors[0]
    if origin is Literal:
        choices = get_args(ann)
        if any(value == c and type(value) is type(c) for c in choices):
            return None
        return (f"input should be {' or '.join(repr(c) for c in choices)} "
                f"(got {_short(value)})")
    if ann is float or ann is int:
        if isinstance(value, bool) or not isinstance(value, int | float):
            what = "a number" if ann is float else "an integer"
            return f"input should be {what} (got {_short(value)})"
        if ann is int and isinstance(value, float):
            return f"input should be an integer (got {_short(value)})"
        if math.isfinite(value) and abs(value) > MAX_MAGNITUDE:
            return (f"{value:.3g} is beyond the range of ttbs (magnitudes up to "
                    f"{MAX_MAGNITUDE:.0e})")
        return None
    if ann is bool:
        return None if isinstance(value, bool) else (
            f"input should be true or false (got {_short(value)})")
    if ann is str:
        return None if isinstance(value, str) else (
            f"input should be a string (got {_short(value)})")
    if origin in (tuple, list):
        if not isinstance(value, list | tuple):
            return f"input should be an array (got {_short(value)})"
        args = get_args(ann)
        for i, item in enumerate(value):
            if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
                sub = args[0]
            elif origin is tuple:
                if i >= len(args):
                    return None
                sub = args[i]
            else:
                sub = args[0] if args else Any
            err = _kind_error(sub, item)
            if err is not None:
                return f"[{i}]" + (err if err.startswith(("[", ".")) else ": " + err)
        return None
    if origin is dict:
        if not isinstance(value, Mapping):
            return f"input should be a table (got {_short(value)})"
        args = get_args(ann)
        for k, item in value.items():
            err = _kind_error(args[1] if len(args) == 2 else Any, item)
            if err is not None:
                return f".{k}" + (err if err.startswith(("[", ".")) else ": " + err)
    return None


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to ``limit`` characters (an error line never echoes 2 MB)."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[: limit - 20]}... ({len(text)} characters)"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _strict_kinds(cls, value: Any, info: Any) -> Any:
        field = cls.model_fields.get(info.field_name)
        if field is not None:
            err = _kind_error(field.annotation, value)
            if err is not None:
                raise ValueError(err if err.startswith(("[", ".")) else f"@: {err}")
        return value


# --------------------------------------------------------------------------- vehicles


class TenDof(_Strict):
    """10-DOF vehicle (``docs/method.md``); SI units, 2D values (both sides together)."""

    type: str = "10dof"
    count: int = Field(1, ge=1, le=MAX_VEHICLES)
    body_mass: float = Field(gt=0)
    body_pitch_inertia: float = Field(gt=0)
    bogie_mass: float = Field(gt=0)
    bogie_pitch_inertia: float = Field(gt=0)
    wheelset_mass: float = Field(gt=0)
    primary_stiffness: float = Field(gt=0)
    primary_damping: float = Field(ge=0)
    secondary_stiffness: float = Field(gt=0)
    secondary_damping: float = Field(ge=0)
    bogie_half_spacing: float = Field(gt=0)
    half_wheelbase: float = Field(gt=0)
    wheel_radius: float = Field(0.43, gt=0)
    length: float = Field(gt=0)

    @model_validator(mode="after")
    def _overhang(self) -> TenDof:
        overhang = self.length / 2 - self.bogie_half_spacing - self.half_wheelbase
        if overhang < 0:
            raise ValueError(
                f"length: the bogies stick out of the vehicle: length/2 - bogie_half_spacing - "
                f"half_wheelbase = {overhang:.4g} m < 0"
            )
        return self


class SprungMass(_Strict):
    """A body on a spring-dashpot over one contact point, with an optional wheel mass."""

    type: Literal["sprung-mass"] = "sprung-mass"
    count: int = Field(1, ge=1, le=MAX_VEHICLES)
    mass: float = Field(gt=0)
    stiffness: float = Field(gt=0)
    damping: float = Field(0.0, ge=0)
    wheel_mass: float = Field(0.0, ge=0)
    wheel_radius: float = Field(0.43, gt=0)
    length: float = Field(gt=0)


class Axle(_Strict):
    offset: float = Field(ge=0)
    load: float = Field(gt=0)


class MovingForce(_Strict):
    """Constant vertical axle forces (N, downward) at offsets behind the vehicle's front end."""

    type: Literal["moving-force"] = "moving-force"
    count: int = Field(1, ge=1, le=MAX_VEHICLES)
    axles: list[Axle] = Field(min_length=1)
    length: float = Field(gt=0)

    @model_validator(mode="after")
    def _inside(self) -> MovingForce:
        for i, a in enumerate(self.axles):
            if a.offset > self.length:
                raise ValueError(
                    f"axles[{i}].offset: {a.offset} m lies behind the vehicle's rear end "
                    f"(length {self.length} m)"
                )
        return self


Vehicle = TenDof | SprungMass | MovingForce
_VEHICLE_MODELS: dict[str, type[_Strict]] = {
    "10dof": TenDof,
    "sprung-mass": SprungMass,
    "moving-force": MovingForce,
}


class Train(_Strict):
    speed_kmh: float | None = Field(None, gt=0)
    speed: float | None = Field(None, gt=0)
    head: float = 0.0
    preset: str | None = None
    vehicles: tuple[Vehicle, ...] = ()

    @property
    def v(self) -> float:
        """Speed (m/s)."""
        return self.speed if self.speed is not None else self.speed_kmh / 3.6  # type: ignore[operator]


# --------------------------------------------------------------------------- contact


class Contact(_Strict):
    model: Literal["linear-hertz", "hertz", "rigid"] = "linear-hertz"
    roll: Literal["free", "rigid"] = "free"
    """Two rails: ``free``, the in-plane wheelset rolls freely between its two Hertz springs
    (equal wheel loads, it rides the mean of its rails); ``rigid``: it cannot roll (a cross-level
    or a deck twist moves load from one wheel to the other)."""
    tread: Literal["conical", "worn"] | None = None
    G: float | None = Field(None, gt=0)
    stiffness: float | None = Field(None, gt=0)
    penalty: float | None = Field(None, gt=0)

    @property
    def rigid_penalty(self) -> float:
        """Stiffness (N/m) of the penalty spring of rigid contact for a wheel with mass."""
        return 1e11 if self.penalty is None else self.penalty


# --------------------------------------------------------------------------- track


MIN_SPAN = 0.01
"""Shortest span (m) of a beam or girder bridge: shorter ones are typing errors, and their
elements would round to zero length at the bridge's position."""


class TrackWindow(_Strict):
    """The moving track window (``track.window``): the train-track subsystem holds the track
    from ``behind`` m behind the last axle to at least ``ahead`` m ahead of the first; the
    window moves on, by whole sleeper bays, when the train has run ``shift`` m. Outside it the
    track moves with the deck (or the ground) under it."""

    ahead: float = Field(50.0, gt=0, le=1e5)
    behind: float = Field(50.0, ge=0, le=1e5)
    shift: float = Field(20.0, gt=0, le=1e5)


class Rail(_Strict):
    EI: float = Field(1.325e7, gt=0)
    mass: float = Field(121.28, gt=0)


class Layer(_Strict):
    name: str
    k: float = Field(gt=0)
    c: float = Field(0.0, ge=0)
    mass: float | None = Field(None, gt=0)
    lump: bool = False


DEFAULT_LAYERS = (
    {"name": "pad", "k": 1.3e8, "c": 1.5e5, "mass": 251.0},
    {"name": "ballast", "k": 2.755e8, "c": 1.176e5, "mass": 1062.8},
    {"name": "subgrade", "k": 1.55e8, "c": 6.23e4},
)
DEFAULT_BRIDGE_LAYERS = (
    {"name": "pad", "k": 1.3e8, "c": 1.5e5, "mass": 251.0},
    {"name": "ballast", "k": 2.755e8, "c": 1.176e5, "mass": 1062.8, "lump": True},
)


class LayeredTrack(_Strict):
    model: Literal["layered"] = "layered"
    rail: Rail = Rail()
    sleeper_spacing: float = Field(0.6, gt=0)
    elements_per_bay: int = Field(2, ge=1, le=100)
    layers: tuple[Layer, ...] = tuple(Layer(**d) for d in DEFAULT_LAYERS)  # type: ignore[arg-type]
    bridge_layers: tuple[Layer, ...] = tuple(
        Layer(**d) for d in DEFAULT_BRIDGE_LAYERS  # type: ignore[arg-type]
    )
    approach: tuple[float, float] = (30.0, 30.0)
    ends: Literal["clamped", "pinned", "free"] = "clamped"
    window: TrackWindow | None = None

    @model_validator(mode="after")
    def _stacks(self) -> LayeredTrack:
        for key, stack in (("layers", self.layers), ("bridge_layers", self.bridge_layers)):
            if not stack:
                raise ValueError(f"{key}: at least one layer is needed")
            for i, lay in enumerate(stack[:-1]):
                if lay.mass is None:
                    raise ValueError(
                        f"{key}[{i}].mass: a layer above the last one needs a mass below its "
                        "spring (merge massless springs into one layer)"
                    )
                if lay.lump:
                    raise ValueError(f"{key}[{i}].lump: only the last bridge layer may be lumped")
        last = self.layers[-1]
        if last.mass is not None or last.lump:
            raise ValueError(
                f"layers[{len(self.layers) - 1}]: the last ground layer ends on rigid ground; "
                "give it no mass and no lump"
            )
        lastb = self.bridge_layers[-1]
        if lastb.mass is not None and not lastb.lump:
            raise ValueError(
                f"bridge_layers[{len(self.bridge_layers) - 1}].mass: the last bridge layer's "
                "spring ends on the deck; its mass must be lumped (lump = true) or omitted"
            )
        _check_approach(self.approach)
        return self


class RailSection(_Strict):
    """One rail of the 3D track (CHN60 by default, Zhai et al. 2004): Iy vertical bending."""

    E: float = Field(2.059e11, gt=0)
    G: float = Field(7.92e10, gt=0)
    A: float = Field(7.745e-3, gt=0)
    Iy: float = Field(3.217e-5, gt=0)
    Iz: float = Field(5.24e-6, gt=0)
    J: float = Field(2.1e-6, gt=0)
    mass: float = Field(60.64, gt=0)


class SleeperSection(_Strict):
    """A sleeper across the track (a beam along y): Iy vertical bending; mass of the whole."""

    E: float = Field(3.6e10, gt=0)
    G: float = Field(1.5e10, gt=0)
    A: float = Field(0.057, gt=0)
    Iy: float = Field(1.8e-4, gt=0)
    Iz: float = Field(1.2e-3, gt=0)
    J: float = Field(2.0e-4, gt=0)
    mass: float = Field(251.0, gt=0)
    length: float = Field(2.6, gt=0)


class Pad(_Strict):
    k: float = Field(6.5e7, gt=0)
    c: float = Field(7.5e4, ge=0)
    k_lateral: float = Field(2.0e7, gt=0)
    c_lateral: float = Field(5.0e4, ge=0)


class Ballast(_Strict):
    k: float = Field(1.3775e8, gt=0)
    c: float = Field(5.88e4, ge=0)
    mass: float = Field(531.4, gt=0)


class Subgrade(_Strict):
    k: float = Field(7.75e7, gt=0)
    c: float = Field(3.115e4, ge=0)


class LayeredTrack3D(_Strict):
    """The 3D track: two rails on sleeper beams, pads, ballast and subgrade per rail seat."""

    model: Literal["layered3d"] = "layered3d"
    gauge: float = Field(1.435, gt=0)
    offset: float = 0.0
    rail: RailSection = RailSection()
    sleeper_spacing: float = Field(0.6, gt=0)
    elements_per_bay: int = Field(2, ge=1, le=100)
    sleeper: SleeperSection = SleeperSection()
    pad: Pad = Pad()
    ballast: Ballast = Ballast()
    subgrade: Subgrade = Subgrade()
    approach: tuple[float, float] = (30.0, 30.0)
    lump_ballast: bool = True
    ends: Literal["clamped", "pinned", "free"] = "clamped"
    window: TrackWindow | None = None

    @model_validator(mode="after")
    def _geometry(self) -> LayeredTrack3D:
        _check_approach(self.approach)
        if self.sleeper.length <= self.gauge:
            raise ValueError(f"sleeper.length: {self.sleeper.length} m does not reach both "
                             f"rails (gauge {self.gauge} m)")
        return self


class NoTrack(_Strict):
    model: Literal["none"] = "none"


# --------------------------------------------------------------------------- bridge


class Damping(_Strict):
    ratio: float | None = Field(None, ge=0, lt=1)
    frequencies: tuple[float, float] | None = None
    alpha: float | None = Field(None, ge=0)
    beta: float | None = Field(None, ge=0)

    @model_validator(mode="after")
    def _one_rule(self) -> Damping:
        rule1 = self.ratio is not None or self.frequencies is not None
        rule2 = self.alpha is not None or self.beta is not None
        if rule1 and rule2:
            raise ValueError("give either ratio (and frequencies) or alpha and beta, not both")
        if self.frequencies is not None and any(f < 0 for f in self.frequencies):
            raise ValueError("frequencies: must be >= 0 (0.0 picks a bending frequency)")
        return self


class _AnyBridge(_Strict):
    """Keys of every bridge model: damping, and the reduction to modes."""

    damping: Damping = Damping(ratio=0.01, frequencies=(0.0, 0.0))
    mass_includes_track: bool | None = None
    """Whether the bridge's mass already holds the track on it (rails, sleepers, ballast):
    ``false``, the track's masses come on top of it; ``true``, ttbs takes the track's mass on
    the deck off the deck (``docs/cases.md``); not given: as ``false``, with a warning when a
    track with mass lies on the bridge."""
    modes: int | None = Field(None, ge=1, le=100_000)
    f_max: float | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _reduction(self) -> _AnyBridge:
        if self.modes is not None and self.f_max is not None:
            raise ValueError("modes: give either modes or f_max, not both")
        return self


class Pier(_Strict):
    """Piers under the interior supports of a ``beam`` or ``girder3d`` bridge: columns from the
    ground to the deck axis, fixed at their foot; the bearings sit on their tops. 2D: axial bars
    (``E A`` and ``mass``); 3D: frame elements, ``Iy`` bending in the x-z plane (along the
    bridge), ``Iz`` in the y-z plane (across it), ``J`` torsion about the vertical."""

    height: float | tuple[float, ...]
    E: float = Field(gt=0)
    A: float = Field(gt=0)
    mass: float = Field(gt=0)
    G: float | None = Field(None, gt=0)
    Iy: float | None = Field(None, gt=0)
    Iz: float | None = Field(None, gt=0)
    J: float | None = Field(None, gt=0)
    mass_polar: float | None = Field(None, gt=0)
    elements: int = Field(4, ge=1, le=1000)

    @model_validator(mode="after")
    def _heights(self) -> Pier:
        hs = self.height if isinstance(self.height, tuple) else (self.height,)
        for i, h in enumerate(hs):
            if not h > 0:
                where = f"[{i}]" if isinstance(self.height, tuple) else ""
                raise ValueError(f"height{where}: must be > 0 (got {h})")
        return self

    def heights(self, n: int) -> tuple[float, ...]:
        """The height of each of the ``n`` interior supports."""
        h = self.height
        return h if isinstance(h, tuple) else (h,) * n


def _check_approach(approach: tuple[float, float]) -> None:
    for i, a in enumerate(approach):
        if not a >= 0:
            raise ValueError(f"approach[{i}]: must be >= 0 (got {a:g})")


def _check_stations(stations: tuple[dict[str, float], ...], fields: tuple[str, ...],
                    length: float) -> None:
    """Stations ``{x, field = value, ...}``: x increasing within the bridge, values > 0."""
    last = -np.inf
    for i, st in enumerate(stations):
        if "x" not in st:
            raise ValueError(f"stations[{i}].x: required key is missing")
        for k, v in st.items():
            if k != "x" and k not in fields:
                raise ValueError(f"stations[{i}].{k}: not a key of a station; choose from "
                                 f"x, {', '.join(fields)}")
            if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v):
                raise ValueError(f"stations[{i}].{k}: must be a finite number (got {v!r})")
            if k != "x" and not v > 0:
                raise ValueError(f"stations[{i}].{k}: must be > 0 (got {v})")
        x = float(st["x"])
        if not 0.0 <= x <= length + 1e-9:
            raise ValueError(f"stations[{i}].x: {x} m is not on the bridge (0 to {length} m "
                             "from its start)")
        if x <= last:
            raise ValueError(f"stations[{i}].x: the stations must be in increasing x")
        last = x


def station_values(stations: tuple[dict[str, float], ...], key: str, x: FloatArray
                   ) -> FloatArray | None:
    """``key`` at ``x`` (from the bridge start) interpolated linearly between the stations
    that give it (constant beyond the first and the last); ``None`` if none gives it."""
    pts = [(float(st["x"]), float(st[key])) for st in stations if key in st]
    if not pts:
        return None
    xs, vs = np.array(pts).T
    return np.interp(x, xs, vs)


class BeamBridge(_AnyBridge):
    model: Literal["beam"] = "beam"
    spans: tuple[float, ...] = Field(min_length=1)
    continuous: bool = False
    EI: float | tuple[float, ...] | None = None
    mass: float | tuple[float, ...] | None = None
    elements_per_span: int = Field(16, ge=2, le=100_000)
    stations: tuple[dict[str, float], ...] = ()
    """Sections varying along the bridge: ``{x, EI, mass}`` at stations (x from the bridge
    start), linear between them; every element takes the values at its midpoint."""
    bearing_stiffness: float | None = Field(None, gt=0)
    """Vertical stiffness of the bearing at every support (N/m); none: rigid."""
    piers: Pier | None = None

    @model_validator(mode="after")
    def _spans(self) -> BeamBridge:
        for i, s in enumerate(self.spans):
            if s <= 0:
                raise ValueError(f"spans[{i}]: must be > 0 (got {s})")
            if s < MIN_SPAN:  # its nodes would round onto each other along the track
                raise ValueError(f"spans[{i}]: {s:g} m is shorter than {MIN_SPAN:g} m (a span "
                                 "in metres?)")
        _check_stations(self.stations, ("EI", "mass"), self.length)
        for key in ("EI", "mass"):
            v = getattr(self, key)
            if v is None:
                if not any(key in st for st in self.stations):
                    raise ValueError(f"{key}: required key is missing (give it, or give it "
                                     "at the stations)")
                continue
            vals = v if isinstance(v, tuple) else (v,)
            if isinstance(v, tuple) and len(v) != len(self.spans):
                raise ValueError(f"{key}: one value a span: {len(v)} values for "
                                 f"{len(self.spans)} spans")
            for i, x in enumerate(vals):
                if not x > 0:
                    where = f" for span {i + 1}" if isinstance(v, tuple) else ""
                    raise ValueError(f"{key}: input should be greater than 0 (got {x!r}{where})")
        _check_piers(self.piers, len(self.spans), three_d=False)
        return self

    def per_span(self, key: str) -> tuple[float, ...]:
        """``EI`` or ``mass`` of every span (a single value serves all; given only at the
        stations: the first station's, which the stations then override)."""
        v = getattr(self, key)
        if v is None:
            v = next(float(st[key]) for st in self.stations if key in st)
        return v if isinstance(v, tuple) else (v,) * len(self.spans)

    @property
    def length(self) -> float:
        return float(sum(self.spans))


def _check_piers(piers: Pier | None, n_spans: int, three_d: bool) -> None:
    if piers is None:
        return
    if n_spans < 2:
        raise ValueError("piers: a bridge of one span has no pier (its ends are abutments)")
    if isinstance(piers.height, tuple) and len(piers.height) != n_spans - 1:
        raise ValueError(f"piers.height: one height a pier: {len(piers.height)} values for "
                         f"{n_spans - 1} piers")
    if three_d:
        for k in ("G", "Iy", "Iz", "J"):
            if getattr(piers, k) is None:
                raise ValueError(f"piers.{k}: required key is missing (a 3D pier is a frame "
                                 "member: give G, Iy, Iz and J)")


class Section3D(_Strict):
    """A 3D beam section: Iy vertical bending, Iz lateral, J torsion; mass (kg/m) and the
    polar mass moment (kg m^2/m; none: ``mass (Iy + Iz) / A``, the section's own mass spread
    as its area is, as for piers and ``frame`` sections)."""

    E: float = Field(gt=0)
    G: float = Field(gt=0)
    A: float = Field(gt=0)
    Iy: float = Field(gt=0)
    Iz: float = Field(gt=0)
    J: float = Field(gt=0)
    mass: float = Field(gt=0)
    mass_polar: float | None = Field(None, gt=0)


class Girder3DBridge(_AnyBridge):
    """Spans of a spine beam (3D frame elements along the deck axis y = 0) on bearings."""

    model: Literal["girder3d"] = "girder3d"
    spans: tuple[float, ...] = Field(min_length=1)
    continuous: bool = False
    section: Section3D | tuple[Section3D, ...]
    bearings: tuple[float, ...] = Field((-2.5, 2.5), min_length=1)
    bearing_stiffness: float | None = Field(None, gt=0)
    """Vertical stiffness of each bearing (N/m); none: rigid bearings."""
    elements_per_span: int = Field(16, ge=2, le=100_000)
    stations: tuple[dict[str, float], ...] = ()
    """Sections varying along the bridge: ``{x, A, Iy, ...}`` at stations (x from the bridge
    start), linear between them; every element takes the values at its midpoint."""
    piers: Pier | None = None
    track_offset: float = 0.0
    """With no track model: the lateral position of the track the wheels run on (m)."""
    gauge: float = Field(1.435, gt=0)
    """With no track model: the distance between the two wheels' contact lines (m)."""

    @model_validator(mode="after")
    def _spans(self) -> Girder3DBridge:
        for i, s in enumerate(self.spans):
            if s <= 0:
                raise ValueError(f"spans[{i}]: must be > 0 (got {s})")
            if s < MIN_SPAN:  # its nodes would round onto each other along the track
                raise ValueError(f"spans[{i}]: {s:g} m is shorter than {MIN_SPAN:g} m (a span "
                                 "in metres?)")
        if len(set(self.bearings)) != len(self.bearings):
            raise ValueError("bearings: two bearings at the same lateral position")
        if isinstance(self.section, tuple) and len(self.section) != len(self.spans):
            raise ValueError(f"section: one section a span: {len(self.section)} for "
                             f"{len(self.spans)} spans")
        _check_stations(self.stations, tuple(Section3D.model_fields), self.length)
        _check_piers(self.piers, len(self.spans), three_d=True)
        return self

    def sections(self) -> tuple[Section3D, ...]:
        s = self.section
        return s if isinstance(s, tuple) else (s,) * len(self.spans)

    @property
    def length(self) -> float:
        return float(sum(self.spans))


class FrameBridge(_AnyBridge):
    """A user's own 3D model as tables (``docs/bridges3d.md``): nodes and elements in CSV
    files, sections, supports, rigid links, point masses and the deck axis."""

    model: Literal["frame"] = "frame"
    nodes: str
    elements: str
    sections: tuple[dict[str, Any], ...] = Field(min_length=1)
    supports: tuple[dict[str, Any], ...] = ()
    links: tuple[dict[str, Any], ...] = ()
    masses: tuple[dict[str, Any], ...] = ()
    deck: tuple[int, ...] = Field(min_length=2)
    ernst: bool = False


class CableStayedBridge(_AnyBridge):
    """A three-span cable-stayed bridge generated in its dead-load state
    (``docs/bridges3d.md``); every key has the generator's default."""

    model: Literal["cable-stayed"] = "cable-stayed"
    main_span: float = Field(400.0, gt=0)
    side_span: float = Field(180.0, gt=0)
    tower_height: float = Field(100.0, gt=0)
    tower_shape: Literal["H", "A", "single"] = "H"
    stays_per_plane: int = Field(20, ge=2, le=1000)
    arrangement: Literal["semi-fan", "fan"] = "semi-fan"
    deck_section: dict[str, float] | None = None
    cable_section: dict[str, float] | None = None
    tower_section: dict[str, float] | None = None
    crossbeam_section: dict[str, float] | None = None
    deck_width: float = Field(20.0, gt=0)
    superimposed_mass: float = Field(3000.0, ge=0)
    superimposed_polar: float | None = Field(None, ge=0)
    first_stay: float = Field(20.0, gt=0)
    anchor_spacing: float = Field(2.5, gt=0)
    pier_height: float = Field(40.0, gt=0)
    bearing_depth: float = Field(3.0, ge=0)
    tower_bearing: Literal["vertical", "lateral"] = "vertical"
    auxiliary_piers: tuple[float, ...] = ()
    anchor_pier: bool = True
    elements_between_anchorages: int = Field(2, ge=1, le=1000)
    ernst: bool = True
    deck_geometric: bool = True

    @property
    def length(self) -> float:
        return float(self.main_span + 2 * self.side_span)

    def generator_keys(self) -> dict[str, Any]:
        return self.model_dump(exclude={"model", "damping", "modes", "f_max",
                                        "mass_includes_track"}, exclude_none=True)


class MatricesBridge(_AnyBridge):
    """A bridge from another program: K, M in Matrix Market files, a DOF table, and the deck
    line (``docs/cases.md``). ``damping``: a ``C.mtx`` file, or the damping rule of any bridge;
    ``deck``: node ids of the deck axis, in order along x."""

    model: Literal["matrices"] = "matrices"
    stiffness: str
    mass: str
    damping: Damping | str = Damping(ratio=0.01, frequencies=(0.0, 0.0))  # type: ignore[assignment]
    dofs: str
    deck: tuple[int, ...] = Field(min_length=2)

    @property
    def damping_file(self) -> str | None:
        return self.damping if isinstance(self.damping, str) else None

    @property
    def damping_rule(self) -> Damping:
        return self.damping if isinstance(self.damping, Damping) else Damping(ratio=0.01)


class NoBridge(_Strict):
    model: Literal["none"] = "none"


# --------------------------------------------------------------------------- irregularity


class NoIrregularity(_Strict):
    model: Literal["none"] = "none"


class HarmonicIrregularity(_Strict):
    model: Literal["harmonic"] = "harmonic"
    amplitude: float
    wavelength: float = Field(gt=0)
    phase: float = 0.0


class PsdIrregularity(_Strict):
    model: Literal["psd"] = "psd"
    spectrum: str
    wavelengths: tuple[float, float] = (1.0, 80.0)
    seed: int = Field(1, ge=0)
    rails: Literal["independent", "same", "cross-level"] = "independent"
    cross_level: str | None = None
    """With ``rails = "cross-level"``: the spectrum of the height difference of the rails
    (default: the one that goes with ``spectrum``, e.g. ``german-low-cross-level``)."""

    @model_validator(mode="after")
    def _cross_level(self) -> PsdIrregularity:
        from ttbs.excitation.irregularity import unknown_spectrum
        from ttbs.excitation.spectra import CROSS_LEVEL_OF, SPECTRA

        if self.spectrum not in SPECTRA:  # before the cross-level spectrum it would pick
            raise ValueError(f"spectrum: {unknown_spectrum(self.spectrum)}")
        if self.cross_level is not None and self.rails != "cross-level":
            raise ValueError('cross_level: only with rails = "cross-level"')
        if self.rails == "cross-level":
            name = self.cross_level or CROSS_LEVEL_OF.get(self.spectrum)
            if name is None:
                raise ValueError(f"cross_level: no cross-level spectrum goes with "
                                 f"{self.spectrum!r}; give one of "
                                 f"{', '.join(n for n in SPECTRA if 'cross' in n)} (or any "
                                 "spectrum name)")
            if name not in SPECTRA:
                raise ValueError(f"cross_level: unknown spectrum {name!r}; choose one of "
                                 f"{', '.join(SPECTRA)}")
        return self


class FileIrregularity(_Strict):
    model: Literal["file"] = "file"
    path: str | None = None
    path_left: str | None = None
    path_right: str | None = None

    @model_validator(mode="after")
    def _paths(self) -> FileIrregularity:
        one = self.path is not None
        two = (self.path_left is not None, self.path_right is not None)
        if one and any(two):
            raise ValueError("path: give either path (both rails) or path_left and path_right")
        if not one and not all(two):
            missing = "path_right" if two[0] else ("path_left" if two[1] else "path")
            raise ValueError(f"{missing}: required key is missing")
        return self


# --------------------------------------------------------------------------- solver, output


class Solver(_Strict):
    method: Literal["uts", "mts"] = "uts"
    dt: Annotated[float, Field(gt=0)] | Literal["auto"] = 1e-4
    ratio: Annotated[int, Field(ge=1)] | Literal["auto"] = 5
    partition: Literal["bridge", "rail"] = "bridge"
    coupling: Literal["staggered", "iterated", "gc", "ph", "conserving"] = "iterated"
    acceleration: Literal["none", "aitken", "iqn-ils"] = "none"
    relaxation: float = Field(1.0, gt=0, le=1)
    transfer: Literal["end", "average"] = "end"
    predictor: Literal["constant-acceleration", "linear"] = "constant-acceleration"
    tol: float = Field(1e-8, gt=0, lt=1)
    max_iter: int = Field(20, ge=1, le=1000)
    beta: float = Field(0.25, gt=0)
    gamma: float = Field(0.5, ge=0.5)
    after: float = Field(0.0, ge=0)
    t_end: float | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _floors(self) -> Solver:
        if self.tol < 1e-14:
            raise ValueError(f"tol: {self.tol:g} is below 1e-14, where the relative change of "
                             "the interface motion is lost in double-precision round-off")
        return self


class Probe(_Strict):
    name: str = Field(min_length=1)
    x: float
    on: Literal["bridge", "rail", "rail-left", "rail-right"] = "bridge"
    y: float = 0.0
    component: Literal["uz", "uy", "ux", "rx", "ry"] = "uz"


class Output(_Strict):
    every: int = Field(1, ge=1, le=MAX_STEPS)
    probes: tuple[Probe, ...] = Field((), max_length=MAX_PROBES)
    assessment: tuple[float, float] | None = None
    """``[x_start, x_end]`` (m): the wheel-rail and car-body peaks count the instants when the
    wheelset (the vehicle's middle) is between them; default: the bridge and 10 m around it,
    at least 5 m inside the track's ends (``results.assessment_window``)."""

    @model_validator(mode="after")
    def _assessment(self) -> Output:
        if self.assessment is not None and not self.assessment[0] < self.assessment[1]:
            raise ValueError(f"assessment: must be [x_start, x_end] with x_start < x_end "
                             f"(got {list(self.assessment)})")
        return self


# --------------------------------------------------------------------------- the case


_SELECTORS: dict[str, tuple[str, str, dict[str, type[_Strict]]]] = {
    # table: (selector key, default, {value: model})
    "track": ("model", "none", {"none": NoTrack, "layered": LayeredTrack,
                                "layered3d": LayeredTrack3D}),
    "bridge": ("model", "none", {"none": NoBridge, "beam": BeamBridge,
                                 "matrices": MatricesBridge, "girder3d": Girder3DBridge,
                                 "frame": FrameBridge, "cable-stayed": CableStayedBridge}),
    "irregularity": (
        "model",
        "none",
        {
            "none": NoIrregularity,
            "harmonic": HarmonicIrregularity,
            "psd": PsdIrregularity,
            "file": FileIrregularity,
        },
    ),
}
_PLAIN: dict[str, type[_Strict]] = {"contact": Contact, "solver": Solver, "output": Output}

EXCLUSIVE: tuple[tuple[str, ...], ...] = (
    ("train.speed_kmh", "train.speed"),
    ("train.preset", "train.vehicles"),
    ("contact.tread", "contact.G", "contact.stiffness"),
    ("bridge.damping.ratio", "bridge.damping.alpha"),
    ("bridge.damping.ratio", "bridge.damping.beta"),
    ("bridge.damping.frequencies", "bridge.damping.alpha"),
    ("bridge.damping.frequencies", "bridge.damping.beta"),
    ("bridge.modes", "bridge.f_max"),
    ("irregularity.path", "irregularity.path_left"),
    ("irregularity.path", "irregularity.path_right"),
)
"""Groups of keys that exclude each other: setting one by ``with_updates`` drops the others."""


def _model_names(cls: type = _Strict) -> set[str]:
    out = set()
    for sub in cls.__subclasses__():
        out |= {sub.__name__} | _model_names(sub)
    return out


_MODEL_NAMES: set[str] = set()


def _fmt_loc(prefix: str, loc: tuple[Any, ...]) -> str:
    key = prefix
    for part in loc:
        if isinstance(part, str) and (part.startswith(("constrained-", "literal[", "tuple["))
                                      or part in ("float", "int", "str")
                                      or part in _MODEL_NAMES):
            continue  # pydantic's tag of a union member, not a key
        if isinstance(part, int):
            key += f"[{part}]"
        else:
            key = f"{key}.{part}" if key else str(part)
    return key


def _validate(model: type[_Strict], data: Any, prefix: str, context: str = "") -> Any:
    """Validate ``data`` with ``model``; turn the first pydantic error into a CaseError."""
    if not isinstance(data, Mapping):
        raise CaseError(prefix, f"expected a table, got {type(data).__name__} {data!r}")
    try:
        return model.model_validate(dict(data))
    except ValidationError as exc:
        errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")
        err = errors[0]
        loc = tuple(err["loc"])
        etype = err["type"]
        if etype == "extra_forbidden":
            sub = model
            for part in loc[:-1]:  # the model that holds the unknown key
                field = sub.model_fields.get(str(part)) if isinstance(part, str) else None
                ann = getattr(field, "annotation", None)
                sub = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else sub
            hint = _did_you_mean(str(loc[-1]), sub.model_fields)
            raise CaseError(_fmt_loc(prefix, loc), f"unknown key{context}{hint}") from None
        if etype == "missing":
            raise CaseError(_fmt_loc(prefix, loc), "required key is missing") from None
        msg = err["msg"]
        if etype == "too_short":  # pydantic's "tuple should have at least 2 items after
            # validation, not 1"
            least = int(err.get("ctx", {}).get("min_length", 1))
            raise CaseError(_fmt_loc(prefix, loc), f"needs at least {least} "
                            f"item{'' if least == 1 else 's'} (got "
                            f"{_short(err.get('input'))})") from None
        if etype == "value_error":
            # our own model validators: the message starts with the sub-key
            text = msg.removeprefix("Value error, ")
            sub, sep, rest = text.partition(": ")
            if sep and sub == "@":  # the strict kinds: the field itself
                raise CaseError(_fmt_loc(prefix, loc), rest) from None
            if sep and sub.startswith(("[", ".")) and " " not in sub:
                return _raise(_fmt_loc(prefix, loc) + sub, rest)
            if sep and " " not in sub:
                return _raise(_fmt_loc(prefix, loc) + ("." if prefix or loc else "") + sub, rest)
            raise CaseError(_fmt_loc(prefix, loc), text) from None
        got = err.get("input")
        raise CaseError(_fmt_loc(prefix, loc), f"{msg.lower()} (got {_short(got)})") from None


def _did_you_mean(key: str, names: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``names`` to a misspelt ``key``, or ``""``."""
    close = difflib.get_close_matches(key, list(names), n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _raise(key: str, message: str) -> Any:
    key = key.replace(".[", "[")
    raise CaseError(key, message)


def _validate_selected(table: str, raw: Any) -> Any:
    selector, default, models = _SELECTORS[table]
    if not isinstance(raw, Mapping):
        raise CaseError(table, f"expected a table, got {raw!r}")
    choice = raw.get(selector, default)
    if not isinstance(choice, str) or choice not in models:
        raise CaseError(
            f"{table}.{selector}",
            f"unknown model {choice!r}; choose one of {', '.join(sorted(models))}",
        )
    return _validate(models[choice], raw, table, context=f" of {table} model {choice!r}")


def _vehicle(raw: Any, key: str) -> Vehicle:
    if not isinstance(raw, Mapping):
        raise CaseError(key, f"expected a table, got {raw!r}")
    if "type" not in raw:
        for k in raw:  # a misspelt type: named as the unknown key it is
            hint = _did_you_mean(str(k), ("type",))
            if hint:
                raise CaseError(f"{key}.{k}", "unknown key" + hint)
        raise CaseError(f"{key}.type", "required key is missing")
    vtype = raw["type"]
    if not isinstance(vtype, str):
        raise CaseError(f"{key}.type", f"expected a string, got {vtype!r}")
    if vtype in VEHICLES:
        data = library_vehicle(vtype)
        data.update({k: v for k, v in raw.items() if k != "type"})
        data["type"] = vtype
        return _validate(TenDof, data, key, context=f" of a 10dof vehicle ({vtype})")
    if vtype not in _VEHICLE_MODELS:
        names = ", ".join([*_VEHICLE_MODELS, *VEHICLES])
        raise CaseError(f"{key}.type", f"unknown vehicle type {vtype!r}; choose one of {names}")
    model = _VEHICLE_MODELS[vtype]
    return _validate(model, raw, key, context=f" of vehicle type {vtype!r}")


def _train(raw: Any) -> Train:
    if not isinstance(raw, Mapping):
        raise CaseError("train", "the [train] table is required")
    raw = dict(raw)
    for key in raw:  # a misspelt key named before the checks it would make fail
        if key not in Train.model_fields:
            raise CaseError(f"train.{key}", "unknown key" + _did_you_mean(str(key),
                                                                          Train.model_fields))
    n_speed = ("speed_kmh" in raw) + ("speed" in raw)
    if n_speed != 1:
        raise CaseError("train.speed_kmh", "give exactly one of train.speed_kmh and train.speed")
    if ("preset" in raw) == ("vehicles" in raw):
        raise CaseError("train.vehicles", "give exactly one of train.preset and train.vehicles")
    vehicles: list[Vehicle] = []
    if "preset" in raw:
        from ttbs.library.hslm import hslm_axles, hslm_length

        preset = raw["preset"]
        axles = hslm_axles(preset)
        vehicles.append(
            MovingForce(
                axles=[Axle(offset=o, load=p) for o, p in axles], length=hslm_length(preset)
            )
        )
    else:
        rv = raw["vehicles"]
        if not isinstance(rv, list) or not rv:
            raise CaseError("train.vehicles", "expected a non-empty array of tables")
        vehicles = [_vehicle(v, f"train.vehicles[{i}]") for i, v in enumerate(rv)]
    base = {k: v for k, v in raw.items() if k != "vehicles"}
    train = _validate(Train, base, "train")
    return train.model_copy(update={"vehicles": tuple(vehicles)})


class Case:
    """A validated case. Build with :func:`load_case`; modify with :meth:`with_updates`.

    Attributes are the validated tables: ``train``, ``contact``, ``track``, ``bridge``,
    ``irregularity``, ``solver``, ``output`` (frozen pydantic models), plus ``name``,
    ``description`` and ``base_dir`` (the folder relative file paths are read from).
    """

    def __init__(self, raw: Mapping[str, Any], base_dir: Path | None = None) -> None:
        raw = deepcopy(dict(raw))
        self._raw = raw
        self.base_dir = base_dir
        known = {"name", "description", "train", *_SELECTORS, *_PLAIN}
        for key in raw:
            if key not in known:
                raise CaseError(str(key), "unknown key" + _did_you_mean(str(key), known)
                                + " (top-level tables are " + ", ".join(
                                    sorted(known - {"name", "description"})) + ")")
        for key in ("name", "description"):
            if key in raw and not isinstance(raw[key], str):
                raise CaseError(key, f"input should be a string (got {_short(raw[key])})")
        self.name = str(raw.get("name", "case"))
        self.description = str(raw.get("description", ""))
        self.train = _train(raw.get("train"))
        self.contact: Contact = _validate(Contact, raw.get("contact", {}), "contact")
        self.track: LayeredTrack | LayeredTrack3D | NoTrack = _validate_selected(
            "track", raw.get("track", {}))
        self.bridge: BeamBridge | MatricesBridge | Girder3DBridge | NoBridge = _validate_selected(
            "bridge", raw.get("bridge", {}))
        self._bridge_length = self._measure_bridge()
        self.irregularity = _validate_selected("irregularity", raw.get("irregularity", {}))
        self.solver: Solver = _validate(Solver, raw.get("solver", {}), "solver")
        self.output: Output = _validate(Output, raw.get("output", {}), "output")
        self._cross_checks()

    # ------------------------------------------------------------------ derived geometry
    @property
    def has_track(self) -> bool:
        return isinstance(self.track, LayeredTrack | LayeredTrack3D)

    @property
    def is_3d(self) -> bool:
        """Two rails (the 3D track), or a 3D bridge without a track: wheel-rail results get a
        ``side`` dimension."""
        return isinstance(self.track, LayeredTrack3D) or (
            not self.has_track and isinstance(self.bridge, Girder3DBridge | FrameBridge
                                              | CableStayedBridge))

    @property
    def bridge_3d(self) -> bool:
        """A 3D bridge model (its deck twists; a matrices bridge whose deck nodes carry rx)."""
        return isinstance(self.bridge, Girder3DBridge | FrameBridge | CableStayedBridge) or (
            self.__dict__.get("_deck_twists", False))

    @property
    def has_bridge(self) -> bool:
        return isinstance(self.bridge, BeamBridge | MatricesBridge | Girder3DBridge
                          | FrameBridge | CableStayedBridge)

    def _measure_bridge(self) -> float:
        b = self.bridge
        if isinstance(b, BeamBridge | Girder3DBridge | CableStayedBridge):
            return b.length
        if isinstance(b, FrameBridge):
            from ttbs.model.bridges3d import read_frame_tables

            nodes, _ = read_frame_tables(self.path(b.nodes), self.path(b.elements),
                                         [str(sec.get("name")) for sec in b.sections])
            x = {int(r[0]): float(r[1]) for r in nodes}
            missing = [i for i in b.deck if i not in x]
            if missing:
                raise CaseError("bridge.deck", f"node {missing[0]} is not in the node table")
            xs = [x[i] for i in b.deck]
            return max(xs) - min(xs)
        if isinstance(b, MatricesBridge):
            from ttbs.model.substructure import deck_line, read_dof_table

            path = Path(b.dofs)
            if not path.is_absolute() and self.base_dir is not None:
                path = self.base_dir / path
            line = deck_line(read_dof_table(path), list(b.deck))
            self._deck_twists = line.basis == "hermite-z-twist"
            return line.end - line.start
        return 0.0

    def path(self, p: str) -> Path:
        """A file path of the case, relative to the case file's folder."""
        q = Path(p)
        return q if q.is_absolute() or self.base_dir is None else self.base_dir / q

    @property
    def bridge_length(self) -> float:
        """Length of the bridge along x (m); 0 when there is none."""
        return self._bridge_length

    @property
    def bridge_start(self) -> float:
        """x of the bridge start (m): ``approach[0]`` with a track, else 0."""
        return self.track.approach[0] if self.has_track else 0.0  # type: ignore[union-attr]

    @property
    def structure_length(self) -> float:
        """Length of the modelled structure along x (m); 0 when there is none."""
        length = self.bridge_length
        if self.has_track:
            length += sum(self.track.approach)  # type: ignore[union-attr]
        return length

    # ------------------------------------------------------------------ checks
    def _cross_checks(self) -> None:
        total = 0
        for i, veh in enumerate(self.train.vehicles):
            total += veh.count
            if total > MAX_VEHICLES:
                raise CaseError(f"train.vehicles[{i}].count", f"the train has more than "
                                f"{MAX_VEHICLES} vehicles")
        contact_model = self.contact.model
        c = self.contact
        given = [k for k in ("tread", "G", "stiffness") if getattr(c, k) is not None]
        if len(given) > 1:
            raise CaseError(f"contact.{given[1]}", f"give only one of contact.{given[0]} and "
                            f"contact.{given[1]}")
        if contact_model == "rigid" and given:
            raise CaseError(f"contact.{given[0]}", "unknown key of contact model 'rigid'")
        if contact_model != "rigid" and c.penalty is not None:
            raise CaseError("contact.penalty", f"unknown key of contact model {contact_model!r}"
                            " (only 'rigid' has a penalty)")
        if contact_model == "hertz":
            if c.stiffness is not None:
                raise CaseError("contact.stiffness", "unknown key of contact model 'hertz' "
                                "(the nonlinear law needs G or a tread)")
        for i, veh in enumerate(self.train.vehicles):
            if isinstance(veh, SprungMass) and veh.wheel_mass == 0 and contact_model != "rigid":
                raise CaseError(
                    f"train.vehicles[{i}].wheel_mass",
                    "a sprung mass without wheel mass needs contact.model = \"rigid\" "
                    "(its suspension is the contact element)",
                )
        if self.solver.method == "mts" and not self.has_track:
            raise CaseError(
                "solver.method",
                "'mts' needs a track (track.model = 'layered' or 'layered3d'): without one the "
                "wheels touch the deck and the cut would move with the train; use 'uts'",
            )
        if isinstance(self.bridge, Girder3DBridge) and self.has_track:
            for key in ("track_offset", "gauge"):
                if key in self.bridge.model_fields_set:
                    raise CaseError(f"bridge.{key}", "only without a track (track.model = "
                                    "'none'): with a track, its own offset and gauge hold")
        if not self.has_track and not self.has_bridge:
            if self.solver.t_end is None:
                raise CaseError("solver.t_end", "required when both track and bridge are "
                                "'none' (a vehicle-only run on rigid ground)")
            if self.output.probes:
                raise CaseError("output.probes", "no structure to probe: track and bridge are "
                                "both 'none'")
        if self.has_track and not self.has_bridge and self.structure_length <= 0:
            raise CaseError("track.approach", "the track has no length: with bridge.model = "
                            "'none' the track is approach[0] + approach[1] long")
        if not self.has_bridge and not self.output.probes and self.has_track:
            raise CaseError("output.probes", "required when bridge.model is 'none' (give "
                            "probes on = \"rail\")")
        names = [p.name for p in self.output.probes]
        for i, p in enumerate(self.output.probes):
            key = f"output.probes[{i}]"
            if names.index(p.name) != i:
                raise CaseError(f"{key}.name", f"duplicate probe name {p.name!r}")
            rails_3d = isinstance(self.track, LayeredTrack3D)
            if p.on == "rail" and rails_3d:
                raise CaseError(f"{key}.on", "the 3D track has two rails: 'rail-left' or "
                                "'rail-right'")
            if p.on in ("rail-left", "rail-right") and not rails_3d:
                raise CaseError(f"{key}.on", "'rail-left' and 'rail-right' need track.model = "
                                "'layered3d' (the 2D track has one rail line: 'rail')")
            if p.component not in ("uz", "ry") and not (self.is_3d or self.bridge_3d):
                raise CaseError(f"{key}.component", "a 2D model has only 'uz' and 'ry'")
            if p.y != 0.0 and not (p.on == "bridge" and self.bridge_3d):
                raise CaseError(f"{key}.y", "a lateral position needs a 3D bridge (on = "
                                "'bridge')")
            if p.on == "bridge":
                if not self.has_bridge:
                    raise CaseError(f"{key}.on", "there is no bridge (bridge.model = 'none')")
                lo = self.bridge_start
                hi = lo + self.bridge_length
            else:
                if not self.has_track:
                    raise CaseError(f"{key}.on", "there is no rail (track.model = 'none')")
                lo, hi = 0.0, self.structure_length
            if not lo <= p.x <= hi:
                raise CaseError(f"{key}.x", f"{p.x} m is off the {p.on} ({lo:g} .. {hi:g} m)")

    # ------------------------------------------------------------------ size
    def fine_step(self) -> float:
        """The fine step (s): ``solver.dt``, or what ``"auto"`` will choose
        (:func:`ttbs.integrate.steps.auto_steps`)."""
        if self.solver.dt != "auto":
            return float(self.solver.dt)
        f = 1000.0
        if isinstance(self.track, LayeredTrack):
            f = max(f, 4 * self.train.v / self.track.sleeper_spacing)
        return 1.0 / (10 * f)

    def train_length(self) -> float:
        """Length of the train (m): its vehicles end to end."""
        return float(sum(v.length * v.count for v in self.train.vehicles))

    def duration(self) -> tuple[float, str]:
        """The simulated time (s) and the key that sets most of it (``solver.t_end``;
        ``train.head``, the speed key or ``solver.after``); an estimate when ``t_end`` is not
        given (the train's length from its vehicles)."""
        s, t = self.solver, self.train
        speed_key = "train.speed" if t.speed is not None else "train.speed_kmh"
        if s.t_end is not None:
            return float(s.t_end), "solver.t_end"
        run_up = max(-t.head, 0.0)
        rest = max(self.structure_length - max(t.head, 0.0), 0.0) + self.train_length()
        travel = (run_up + rest) / t.v
        key = "train.head" if run_up > rest else speed_key
        if s.after > travel:
            key = "solver.after"
        return travel + s.after, key

    def estimated_dofs(self) -> tuple[int, str]:
        """The DOFs the generated model will have, roughly, and the key that sets most."""
        parts: list[tuple[float, str]] = []
        tr = self.track
        if isinstance(tr, LayeredTrack | LayeredTrack3D):
            bays = self.structure_length / tr.sleeper_spacing
            per_bay = (2 * tr.elements_per_bay + len(tr.layers) if isinstance(tr, LayeredTrack)
                       else 12 * tr.elements_per_bay + 8)
            parts.append((bays * per_bay, "track.sleeper_spacing"))
        b = self.bridge
        if isinstance(b, BeamBridge | Girder3DBridge):
            per_node = 2 if isinstance(b, BeamBridge) else 6
            parts.append((per_node * len(b.spans) * (b.elements_per_span + 1),
                          "bridge.elements_per_span"))
        if not parts:
            return 0, ""
        n, key = max(parts)
        return int(sum(p for p, _ in parts)), key

    def check_size(self) -> None:
        """Refuse, before anything is built, a run too large or too short to mean anything:
        at most :data:`MAX_STEPS` and at least :data:`MIN_STEPS` fine steps, at most
        :data:`MAX_DOFS` estimated DOFs, irregularity wavelengths that the wheels sample at
        two steps a wavelength at least, a PSD grid of at most
        :data:`MAX_IRREGULARITY_POINTS` points."""
        dt = self.fine_step()
        t_end, key = self.duration()
        steps = t_end / dt
        if steps > MAX_STEPS:
            raise CaseError(key, f"the run lasts {t_end:.3g} s: {steps:.3g} steps of "
                            f"solver.dt = {dt:g} s, at most {MAX_STEPS:.0e}; a shorter run "
                            "(solver.t_end, train.head, solver.after) or a larger solver.dt")
        if self.solver.t_end is not None and dt > t_end * (1 + 1e-9):
            raise CaseError("solver.dt", f"{dt:g} s is longer than the run (solver.t_end "
                            f"= {t_end:g} s)")
        if steps < MIN_STEPS and self.solver.t_end is None:  # a given t_end may be one step
            raise CaseError(key,
                            f"the run lasts {t_end:.3g} s, {steps:.3g} steps of solver.dt = "
                            f"{dt:g} s, fewer than {MIN_STEPS}: the train passes within a few "
                            "steps; lower solver.dt (or the speed)")
        n, key = self.estimated_dofs()
        if n > MAX_DOFS:
            raise CaseError(key, f"the model would have about {n:.3g} DOFs, at most "
                            f"{MAX_DOFS:.0e}: fewer elements (or shorter approaches)")
        self._check_wavelengths(dt, t_end)

    def _check_wavelengths(self, dt: float, t_end: float) -> None:
        irr = self.irregularity
        step = self.train.v * dt  # the distance a wheel travels in a step (m)
        if isinstance(irr, HarmonicIrregularity) and irr.wavelength < 2 * step:
            raise CaseError("irregularity.wavelength", f"{irr.wavelength:g} m is shorter than "
                            f"two steps of the train (2 v dt = {2 * step:.3g} m): the wheels "
                            "would sample it below its Nyquist rate; a longer wavelength or a "
                            "smaller solver.dt")
        if isinstance(irr, PsdIrregularity):
            lo, hi = irr.wavelengths
            if not 0 < lo < hi:
                raise CaseError("irregularity.wavelengths", f"must satisfy 0 < min < max, got "
                                f"[{lo:g}, {hi:g}]")
            if lo < 2 * step:
                raise CaseError("irregularity.wavelengths", f"the shortest wavelength {lo:g} m "
                                f"is shorter than two steps of the train (2 v dt = "
                                f"{2 * step:.3g} m): the wheels would sample it below its "
                                "Nyquist rate; a longer one or a smaller solver.dt")
            covered = self.structure_length + self.train_length() + self.train.v * t_end
            points = 64 * max(covered, 1.5 * hi) / lo
            if points > MAX_IRREGULARITY_POINTS:
                raise CaseError("irregularity.wavelengths", f"a shortest wavelength of {lo:g} m "
                                f"over {covered:.3g} m of track needs {points:.3g} grid points, "
                                f"at most {MAX_IRREGULARITY_POINTS:.0e}: a longer shortest "
                                "wavelength or a shorter run")

    # ------------------------------------------------------------------ API
    @property
    def raw(self) -> dict[str, Any]:
        """A copy of the dict the case was built from (before defaults)."""
        return deepcopy(self._raw)

    def with_updates(self, updates: Mapping[str, Any]) -> Case:
        """A new case with dotted keys replaced: ``{"train.speed_kmh": 250.0}``.

        A key of a group that excludes others (``train.speed_kmh`` / ``train.speed``, ...)
        removes the others of its group; a new ``model`` of ``track``, ``bridge`` or
        ``irregularity`` drops the keys the new model does not have. Indices select array entries:
        ``"train.vehicles[0].count"`` or ``"train.vehicles.0.count"``.
        """
        raw = deepcopy(self._raw)
        for key, value in updates.items():
            _set_dotted(raw, key, value)
            table, _, sub = key.partition(".")
            if table in _SELECTORS and sub == _SELECTORS[table][0]:
                # a new model keeps only the keys it knows (the others belonged to the old one)
                fields = _SELECTORS[table][2].get(str(value))
                if fields is not None and isinstance(raw.get(table), dict):
                    raw[table] = {k: v for k, v in raw[table].items() if k in fields.model_fields}
            if key == "contact.model" and isinstance(raw.get("contact"), dict):
                drop = ("tread", "G", "stiffness") if value == "rigid" else ("penalty",)
                for k in drop:
                    raw["contact"].pop(k, None)
            for group in EXCLUSIVE:
                if key in group:
                    for other in group:
                        if other != key:
                            _del_dotted(raw, other)
        return Case(raw, self.base_dir)

    def resolved(self) -> dict[str, Any]:
        """The full case with every default filled in, as a plain dict (TOML-ready)."""
        out: dict[str, Any] = {"name": self.name}
        if self.description:
            out["description"] = self.description
        train = self.train.model_dump(exclude_none=True, exclude={"vehicles", "preset"})
        train["vehicles"] = [v.model_dump(exclude_none=True) for v in self.train.vehicles]
        out["train"] = train
        for key in ("contact", "track", "bridge", "irregularity", "solver", "output"):
            out[key] = getattr(self, key).model_dump(exclude_none=True)
        if isinstance(self.bridge, Girder3DBridge) and self.has_track:
            for key in ("track_offset", "gauge"):  # the track's own hold (a key refused here)
                out["bridge"].pop(key, None)
        return _tomlable(out)

    def to_toml(self) -> str:
        """The resolved case as TOML text (loads back to an equal case)."""
        return tomli_w.dumps(self.resolved())

    def __repr__(self) -> str:
        return f"Case(name={self.name!r})"


def _tomlable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _tomlable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_tomlable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    return obj


_INDEX = __import__("re").compile(r"^(.*)\[(\d+)\]$")


def _split(key: str) -> list[str | int]:
    parts: list[str | int] = []
    for p in key.split("."):
        if not p:
            raise CaseError(key, "empty part in a dotted key")
        m = _INDEX.match(p)
        if m:
            parts.append(m.group(1))
            parts.append(int(m.group(2)))
        elif p.isdigit():
            parts.append(int(p))
        else:
            parts.append(p)
    return parts


def _set_dotted(raw: dict[str, Any], key: str, value: Any) -> None:
    parts = _split(key)
    node: Any = raw
    for i, part in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                raise CaseError(key, f"index {part} is out of range")
            node = node[part]
        else:
            if not isinstance(node, dict):
                raise CaseError(key, f"{part!r} is not inside a table")
            if part in node and not isinstance(node[part], dict | list):
                raise CaseError(key, f"{part!r} is a value, not a table")
            if part not in node:
                node[part] = [] if isinstance(nxt, int) else {}
            node = node[part]
    last = parts[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            raise CaseError(key, f"index {last} is out of range")
        node[last] = value
    else:
        if not isinstance(node, dict):
            raise CaseError(key, "not a table")
        node[last] = value


def _del_dotted(raw: dict[str, Any], key: str) -> None:
    node: Any = raw
    parts = _split(key)
    for part in parts[:-1]:
        if isinstance(node, dict) and part in node:
            node = node[part]
        else:
            return
    if isinstance(node, dict):
        node.pop(parts[-1], None)


def parse_set(item: str) -> tuple[str, Any]:
    """Parse one ``--set KEY=VALUE``; VALUE is TOML (``250``, ``"uts"``, ``[1, 2]``) or a word."""
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key or not text.strip():
        raise CaseError("--set", f"{item!r}: expected KEY=VALUE, for example train.speed_kmh=250")
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        stripped = text.strip()
        if __import__("re").fullmatch(r"[A-Za-z0-9_./\\:+~-]+", stripped):
            value = stripped  # a bare word or path: uts, data/profile.csv
        else:
            raise CaseError("--set", f"{item!r}: {text!r} is not a TOML value") from None
    _split(key)
    return key, value


def embedded_cases() -> dict[str, str]:
    """Names of the embedded cases and their descriptions."""
    out = {}
    for f in sorted(resources.files("ttbs.cases").iterdir(), key=lambda p: p.name):
        if f.name.endswith(".toml"):
            data = tomllib.loads(f.read_text())
            out[f.name.removesuffix(".toml")] = str(data.get("description", ""))
    return out


DEFAULT_CASE = "default"
_MODEL_NAMES.update(_model_names())


def embedded_case_text(name: str) -> str:
    """TOML text of an embedded case."""
    f = resources.files("ttbs.cases") / f"{name}.toml"
    if not f.is_file():
        raise CaseError(
            "case", f"no embedded case {name!r}; choose one of {', '.join(embedded_cases())}"
        )
    return f.read_text()


def load_case(source: str | Path | Mapping[str, Any] | Case | None = None) -> Case:
    """Load a case from a TOML file, a dict, or the name of an embedded case.

    ``None`` gives the embedded default case. Raises :class:`ttbs.errors.CaseError`.
    """
    if isinstance(source, Case):
        return source
    if source is None:
        source = DEFAULT_CASE
    if isinstance(source, Mapping):
        return Case(source)
    path = Path(source)
    if path.suffix == ".toml" or path.exists() or "/" in str(source):
        if not path.is_file():
            raise CaseError(str(path), "case file not found")
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise CaseError(str(path), f"cannot read the case file: {exc}") from None
        try:
            raw = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise CaseError(str(path), f"TOML syntax error: {exc}") from None
        return Case(raw, path.resolve().parent)
    text = embedded_case_text(str(source))
    return Case(tomllib.loads(text))
