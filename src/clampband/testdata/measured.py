"""One measured sine-test FRF (:class:`MeasuredFRF`) and the helpers that pick among them.

Conventions (the same in every file format of :mod:`clampband.testdata`):

- ``response`` is the transmissibility ``H = A_out / A_in``: payload acceleration over the
  base (control) acceleration, complex amplitudes with the ``e^{+i w t}`` convention
  (dimensionless), or an accelerance (acceleration / force, 1/kg) when the file says so;
  magnitude only (real, >= 0, ``has_phase`` False) when the source has no phase;
- ``level_g`` is the base (input) acceleration amplitude, 0-peak, in g
  (:data:`G0_M_S2` m/s^2), for a sweep at constant base acceleration; or
  ``displacement_m`` the base displacement amplitude, 0-peak, in m, for a sweep at
  constant base displacement (the input acceleration ``displacement_m (2 pi f)^2``
  grows with the frequency): exactly one of the two;
- ``direction`` is the sweep direction: ``"up"``, ``"down"`` or ``"unknown"``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from decimal import Decimal

import numpy as np

from ..errors import InputError

#: standard gravity (m/s^2), the g of every level (the value of clampband.sine.spec)
G0_M_S2 = 9.80665

DIRECTIONS = ("up", "down", "unknown")
KINDS = ("transmissibility", "accelerance")
#: the unit of the response of each kind
UNITS = {"transmissibility": "1", "accelerance": "1/kg"}


def _where(source: str) -> str:
    return f" in {source}" if source else ""


def show(value) -> str:
    """``repr`` of a value, numpy scalars as the Python numbers they hold."""
    return repr(value.item() if isinstance(value, np.generic) else value)


@dataclass(frozen=True, eq=False)  # arrays: equal and hashed as objects, not by value
class MeasuredFRF:
    """One measured stepped/swept sine FRF: one response channel, one input level (a
    constant base acceleration or a constant base displacement), one sweep direction.

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Frequencies (Hz), finite, > 0, distinct; sorted ascending on construction (the
        responses with them) when given in sweep order.
    response : numpy.ndarray
        The FRF at each frequency: complex ``H = A_out / A_in`` (``e^{+i w t}``), or the
        magnitude (real, >= 0) when ``has_phase`` is False.
    level_g : float or None
        Base (input) acceleration amplitude, 0-peak (g), > 0, of a sweep at constant
        acceleration; None for a sweep at constant displacement (``displacement_m``).
    direction : str
        Sweep direction: ``"up"``, ``"down"`` or ``"unknown"``.
    channel : str
        Response channel name, non-empty.
    has_phase : bool
        Whether ``response`` is complex (False: magnitude only).
    kind : str
        ``"transmissibility"`` (dimensionless) or ``"accelerance"`` (1/kg).
    source : str
        Where the data came from, e.g. ``"test.uff record 3"``; named in error messages.
    displacement_m : float or None
        Base (input) displacement amplitude, 0-peak (m), finite and > 0, of a sweep at
        constant displacement; None (the default) for one at constant acceleration.
        Exactly one of ``level_g`` and ``displacement_m`` is given.

    Raises
    ------
    clampband.errors.InputError
        One line naming the field, its value and the allowed range; or both or neither
        of ``level_g`` and ``displacement_m`` given.
    """

    frequency_hz: np.ndarray
    response: np.ndarray
    level_g: float | None
    direction: str
    channel: str
    has_phase: bool = True
    kind: str = "transmissibility"
    source: str = ""
    displacement_m: float | None = None

    def __post_init__(self):
        at = _where(self.source)
        try:
            f = np.array(self.frequency_hz, dtype=float, copy=True)
        except (TypeError, ValueError):
            raise InputError(f"frequency_hz{at}: expected numbers (Hz)") from None
        if f.ndim != 1 or f.size == 0:
            raise InputError(f"frequency_hz{at}: expected a 1-D array of at least one "
                             f"frequency, got shape {f.shape}")
        r = np.array(self.response, copy=True)
        if r.shape != f.shape:
            raise InputError(f"response{at}: {r.size} values for {f.size} frequencies "
                             "(one response per frequency)")
        if not isinstance(self.has_phase, bool | np.bool_):
            raise InputError(f"has_phase = {self.has_phase!r}{at}: must be True or False")
        bad = np.flatnonzero(~np.isfinite(f) | ~(f > 0))
        if bad.size:
            i = int(bad[0])
            raise InputError(f"frequency_hz[{i}] = {show(f[i])}{at}: must be finite and > 0 (Hz)")
        r = self._checked_response(r, f, at)
        order = np.argsort(f, kind="stable")
        f, r = f[order], r[order]
        same = np.flatnonzero(np.diff(f) == 0)
        if same.size:
            raise InputError(f"frequency_hz = {show(f[same[0]])}{at}: appears twice "
                             "(one response per frequency)")
        level, disp = self.level_g, self.displacement_m
        if level is not None and disp is not None:
            raise InputError(f"level_g = {show(level)} and displacement_m = {show(disp)}{at}: "
                             "give one of them (a sweep at constant base acceleration or "
                             "at constant base displacement), not both")
        if level is None and disp is None:
            raise InputError(f"no input level{at}: give level_g (base acceleration, g "
                             "0-peak) or displacement_m (base displacement, m 0-peak)")
        if level is not None and not _positive(level):
            raise InputError(f"level_g = {show(level)}{at}: must be > 0 "
                             "(base acceleration amplitude, g 0-peak)")
        if disp is not None and not _positive(disp):
            raise InputError(f"displacement_m = {show(disp)}{at}: must be finite and > 0 "
                             "(base displacement amplitude, m 0-peak)")
        if self.direction not in DIRECTIONS:
            raise InputError(f"direction = {self.direction!r}{at}: must be one of "
                             f"{', '.join(DIRECTIONS)}")
        if not isinstance(self.channel, str) or not self.channel.strip():
            raise InputError(f"channel = {self.channel!r}{at}: must be a non-empty name")
        if self.kind not in KINDS:
            raise InputError(f"kind = {self.kind!r}{at}: must be one of {', '.join(KINDS)}")
        if not isinstance(self.source, str):
            raise InputError(f"source = {self.source!r}: must be a string")
        f.flags.writeable = False
        r.flags.writeable = False
        object.__setattr__(self, "frequency_hz", f)
        object.__setattr__(self, "response", r)
        object.__setattr__(self, "level_g", None if level is None else float(level))
        object.__setattr__(self, "displacement_m", None if disp is None else float(disp))
        object.__setattr__(self, "has_phase", bool(self.has_phase))

    def _checked_response(self, r: np.ndarray, f: np.ndarray, at: str) -> np.ndarray:
        if r.dtype.kind not in "biufc":
            raise InputError(f"response{at}: expected numbers, got {r.dtype}")
        if self.has_phase:
            r = r.astype(complex)
        elif r.dtype.kind == "c":
            if np.any(r.imag != 0):
                raise InputError(f"response{at}: complex values with has_phase False "
                                 "(give the magnitude, or has_phase True)")
            r = r.real.astype(float)
        else:
            r = r.astype(float)
        bad = np.flatnonzero(~np.isfinite(r) if self.has_phase else ~(np.isfinite(r) & (r >= 0)))
        if bad.size:
            i = int(bad[0])
            allowed = "must be finite" if self.has_phase else "must be finite and >= 0 " \
                                                               "(a magnitude)"
            raise InputError(f"response = {show(r[i])} at {f[i]:g} Hz{at}: {allowed}")
        return r

    @property
    def magnitude(self) -> np.ndarray:
        """``|H|`` at each frequency."""
        return np.abs(self.response)

    @property
    def phase_deg(self) -> np.ndarray:
        """The phase of ``H`` (degrees, ``e^{+i w t}``: -90 lags the base by a quarter
        period), NaN everywhere without phase."""
        if not self.has_phase:
            return np.full(self.frequency_hz.size, np.nan)
        return np.degrees(np.angle(self.response))

    @property
    def units(self) -> str:
        """The unit of ``response``: ``"1"`` (transmissibility) or ``"1/kg"``."""
        return UNITS[self.kind]

    @property
    def level_text(self) -> str:
        """The input level in words: ``"0.5 g"``, or ``"1 mm"`` at constant displacement."""
        if self.displacement_m is not None:
            return f"{self.displacement_m * 1e3:g} mm"
        return f"{self.level_g:g} g"

    def input_acceleration_g(self, f=None):
        """The base acceleration amplitude (g 0-peak) at the frequencies ``f`` (Hz).

        ``level_g`` at every frequency, or ``displacement_m (2 pi f)^2 / g0`` for a sweep
        at constant displacement. ``f`` None: the FRF's own frequencies. A float for a
        scalar ``f``, else an array of its shape.
        """
        f = self.frequency_hz if f is None else np.asarray(f, dtype=float)
        if self.displacement_m is not None:
            a = self.displacement_m * (2 * np.pi * f) ** 2 / G0_M_S2
        else:
            a = np.full(np.shape(f), self.level_g)
        return float(a) if np.ndim(a) == 0 else a

    def label(self) -> str:
        """``channel level direction`` in words, e.g. ``"101+Z at 0.5 g, up"`` or
        ``"101+Z at 1 mm, up"``."""
        return f"{self.channel} at {self.level_text}, {self.direction}"

    def to_xarray(self):
        """The FRF along ``frequency`` (Hz) as an :class:`xarray.Dataset`.

        Data variables ``magnitude``, ``phase_deg`` (NaN without phase), ``real`` and
        ``imag`` (NaN without phase); attributes ``level_g`` (constant acceleration) or
        ``displacement_m`` (constant displacement), ``direction``, ``channel``, ``kind``,
        ``source``, ``units``, ``has_phase`` (0 or 1).
        """
        import xarray as xr

        nan = np.full(self.frequency_hz.size, np.nan)
        re = self.response.real.astype(float) if self.has_phase else nan
        im = self.response.imag.astype(float) if self.has_phase else nan
        unit = self.units
        data = {
            "magnitude": ("frequency", self.magnitude, {"units": unit, "long_name": "|H|"}),
            "phase_deg": ("frequency", self.phase_deg,
                          {"units": "degree", "long_name": "phase of H, e^{+i w t}"}),
            "real": ("frequency", re, {"units": unit, "long_name": "real part of H"}),
            "imag": ("frequency", im, {"units": unit, "long_name": "imaginary part of H"}),
        }
        attrs = {"level_g": self.level_g, "displacement_m": self.displacement_m,
                 "direction": self.direction, "channel": self.channel, "kind": self.kind,
                 "source": self.source, "units": unit, "has_phase": int(self.has_phase)}
        attrs = {k: v for k, v in attrs.items() if v is not None}
        return xr.Dataset(data, coords={"frequency": ("frequency", self.frequency_hz,
                                                      {"units": "Hz"})}, attrs=attrs)


def channels(frfs) -> list[str]:
    """The distinct channel names of ``frfs``, in order of first appearance."""
    return list(dict.fromkeys(fr.channel for fr in frfs))


def select(frfs, channel: str | None = None) -> list[MeasuredFRF]:
    """The FRFs of one response channel.

    Parameters
    ----------
    frfs : iterable of MeasuredFRF
    channel : str or None
        The channel to keep; None: the data must hold a single channel.

    Raises
    ------
    clampband.errors.InputError
        None given and the data hold several channels (listed, with the advice to pass
        ``--channel NAME``), or no FRF of the named channel (the available ones listed).
    """
    frfs = list(frfs)
    names = channels(frfs)
    if channel is None:
        if len(names) > 1:
            raise InputError(f"the data hold {len(names)} channels ({', '.join(names)}): "
                             "pass --channel NAME to pick one")
        return frfs
    out = [fr for fr in frfs if fr.channel == channel]
    if not out:
        raise InputError(f"no FRF of channel '{channel}' in the data (channels: "
                         f"{', '.join(names) or 'none'})")
    return out


def level_key(fr: MeasuredFRF) -> float | tuple[str, float]:
    """The key of ``fr``'s input level in :func:`group_by_level`: the level in g, or
    ``("displacement_m", value)`` for a sweep at constant displacement."""
    if fr.displacement_m is not None:
        return ("displacement_m", fr.displacement_m)
    return fr.level_g


def group_by_level(frfs) -> dict[float | tuple[str, float], list[MeasuredFRF]]:
    """The FRFs by input level, each list in the given order.

    Keys: the level in g (a float) for the sweeps at constant acceleration, ascending,
    then ``("displacement_m", value)`` (m) for those at constant displacement, ascending
    (:func:`level_key`: a float and a tuple never collide).
    """
    out: dict = {}
    for fr in frfs:
        out.setdefault(level_key(fr), []).append(fr)
    return dict(sorted(out.items(), key=lambda kv: (1, kv[0][1]) if isinstance(kv[0], tuple)
                       else (0, kv[0])))


def _positive(value) -> bool:
    """A real number (not a bool), finite and > 0."""
    return not isinstance(value, bool) \
        and isinstance(value, int | float | np.integer | np.floating) \
        and math.isfinite(value) and value > 0


def check_level_g(value, where: str) -> float:
    """``value`` as a level in g (a finite number > 0), else a one-line InputError."""
    try:
        level = float(value)
    except (TypeError, ValueError):
        raise InputError(f"level_g = {show(value)}{_where(where)}: must be a number > 0 "
                         "(base acceleration amplitude, g 0-peak)") from None
    if not math.isfinite(level) or level <= 0:
        raise InputError(f"level_g = {show(value)}{_where(where)}: must be > 0 "
                         "(base acceleration amplitude, g 0-peak)")
    return level


_LEVEL = re.compile(r"([-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:e[-+]?\d+)?)\s*(g|m/s\^?2|m/s²)",
                    re.IGNORECASE)


def parse_level(text: str, where: str) -> float:
    """A level with its unit, ``0.5g``, ``0.5 g``, ``4.9m/s2`` or ``4.9 m/s^2``, in g.

    The unit is required (g and m/s^2 differ by ten: a bare number is refused).
    """
    m = _LEVEL.fullmatch(str(text).strip())
    if m is None:
        raise InputError(f"level '{text}'{_where(where)}: expected a number and its unit, "
                         "g or m/s2 (e.g. 0.5g, 4.9m/s2)")
    value = float(m.group(1))
    if m.group(2).lower() != "g":
        value /= G0_M_S2
    if not math.isfinite(value) or value <= 0:
        raise InputError(f"level '{text}'{_where(where)}: must be > 0 "
                         "(base acceleration amplitude, 0-peak)")
    return value


def check_displacement_m(value, where: str) -> float:
    """``value`` as a displacement in m (a finite number > 0), else a one-line InputError."""
    try:
        disp = float(value)
    except (TypeError, ValueError):
        disp = math.nan
    if isinstance(value, bool) or not math.isfinite(disp) or disp <= 0:
        raise InputError(f"displacement_m = {show(value)}{_where(where)}: must be a finite "
                         "number > 0 (base displacement amplitude, m 0-peak)")
    return disp


def check_input(level_g, displacement_m, where: str) -> tuple[float | None, float | None]:
    """The level (g) and displacement (m) given for a whole file: each checked, at most
    one of them (one-line InputError for both)."""
    if level_g is not None and displacement_m is not None:
        raise InputError(f"level_g = {show(level_g)} and displacement_m = "
                         f"{show(displacement_m)} given{_where(where)}: give one of them "
                         "(constant base acceleration or constant base displacement)")
    return (None if level_g is None else check_level_g(level_g, where),
            None if displacement_m is None else check_displacement_m(displacement_m, where))


_DISPLACEMENT = re.compile(r"([-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:e[-+]?\d+)?)\s*(mm|m)",
                           re.IGNORECASE)


def is_displacement(text: str) -> bool:
    """Whether ``text`` is a number with a length unit (mm or m): a displacement."""
    return _DISPLACEMENT.fullmatch(str(text).strip()) is not None


def parse_displacement(text: str, where: str) -> float:
    """A displacement with its unit, ``1mm``, ``1 mm``, ``0.001m``, in m.

    The unit is required (mm and m differ by a thousand: a bare number is refused). A
    value in mm is scaled in decimal: ``1mm`` is exactly ``0.001``.
    """
    m = _DISPLACEMENT.fullmatch(str(text).strip())
    if m is None:
        raise InputError(f"displacement '{text}'{_where(where)}: expected a number and its "
                         "unit, mm or m (e.g. 1mm, 0.001m)")
    number = Decimal(m.group(1))
    value = float(number.scaleb(-3) if m.group(2).lower() == "mm" else number)
    if not math.isfinite(value) or value <= 0:
        raise InputError(f"displacement '{text}'{_where(where)}: must be > 0 "
                         "(base displacement amplitude, 0-peak)")
    return value


def parse_input(text: str, where: str) -> tuple[float | None, float | None]:
    """A level with its unit as ``(level_g, displacement_m)``, one of them None: an
    acceleration (``0.5g``, ``4.9m/s2``, see :func:`parse_level`) or a displacement
    (``1mm``, ``0.001m``, see :func:`parse_displacement`)."""
    if is_displacement(text):
        return None, parse_displacement(text, where)
    if _LEVEL.fullmatch(str(text).strip()) is None:
        raise InputError(f"level '{text}'{_where(where)}: expected a number and its unit, "
                         "g or m/s2 (a base acceleration, e.g. 0.5g, 4.9m/s2) or mm or m "
                         "(a base displacement, e.g. 1mm)")
    return parse_level(text, where), None


def merged_input(own_level, own_disp, given_level, given_disp, where: str
                 ) -> tuple[float | None, float | None]:
    """A record's own level (g) or displacement (m) merged with the one given for the
    whole file: the given one fills in where the record has neither; where both are
    there they must be the same quantity and agree (:func:`same_level`), else one-line
    InputError."""
    if own_level is None and own_disp is None:
        return given_level, given_disp
    if own_level is not None and given_disp is not None:
        raise InputError(f"{where}: level = {show(own_level)} g in the file but displacement "
                         f"{show(given_disp)} m given with it: remove one of them")
    if own_disp is not None and given_level is not None:
        raise InputError(f"{where}: displacement = {show(own_disp)} m in the file but level "
                         f"{show(given_level)} g given with it: remove one of them")
    if own_level is not None:
        return merged(own_level, given_level, "level", where, same_level), None
    return None, merged(own_disp, given_disp, "displacement_m", where, same_level)


def check_direction(value, where: str) -> str:
    """``value`` as a sweep direction (``up``, ``down``, ``unknown``; any case)."""
    text = str(value).strip().lower()
    if text not in DIRECTIONS:
        raise InputError(f"direction = {value!r}{_where(where)}: must be one of "
                         f"{', '.join(DIRECTIONS)}")
    return text


def known(direction: str | None) -> str | None:
    """None for ``"unknown"`` (a direction no one gave), else ``direction``."""
    return None if direction == "unknown" else direction


def merged(own, given, name: str, where: str, same=None):
    """A record's own ``name`` value merged with the one given for the whole file.

    The given value fills in where the record has none; where both are there they must
    agree (``same(a, b)``, default ``==``), else one-line InputError.
    """
    if own is None:
        return given
    if given is not None and not (same or (lambda a, b: a == b))(own, given):
        raise InputError(f"{where}: {name} = {show(own)} in the file but {show(given)} given "
                         f"with it: remove one of them")
    return own


def merged_direction(own, given: str | None, where: str) -> str:
    """A record's own sweep direction merged with the one given for the whole file
    (:func:`merged`).

    Parameters
    ----------
    own : str or None
        The record's direction, any case (:func:`check_direction`); None or
        ``"unknown"``: it has none.
    given : str or None
        The file's, as :func:`given_input` returns it.
    where : str
        Names the record in the one-line InputError of a bad or conflicting direction.

    Returns
    -------
    str
        ``"up"`` or ``"down"``, ``"unknown"`` where neither gives one.
    """
    own = None if own is None else known(check_direction(own, where))
    return merged(own, given, "direction", where) or "unknown"


def given_input(level_g, displacement_m, direction, where: str
                ) -> tuple[float | None, float | None, str | None]:
    """What a reader is given for a whole file, checked (one-line InputError).

    Returns
    -------
    tuple
        ``(level_g, displacement_m, direction)``: the level and displacement of
        :func:`check_input`, the direction of :func:`check_direction` (None for
        ``"unknown"`` or none given). The direction is checked first.
    """
    direction = None if direction is None else known(check_direction(direction, where))
    return (*check_input(level_g, displacement_m, where), direction)


def same_level(a: float, b: float) -> bool:
    """Two levels (g) agree: to 1e-6 relative (a level converted from m/s^2 and back)."""
    return math.isclose(a, b, rel_tol=1e-6)
