"""Every number the paper reports that the report compares with or uses, in one table.

Qin, Yan and Chu, *Dynamic analysis of clamp band joint system subjected to axial
vibration*, J. Sound Vib. (2010). Each entry says what the number is and where in
the paper it stands (figure, equation, section), so a reader can check it. The
report's sections read the numbers from here (``value("primary_resonance")``);
nothing else in :mod:`clampband.report` writes one of them as a literal.
:data:`clampband.studies.calibration.PAPER_TARGETS` holds the same frequencies
(the tests check that they agree; the study layer does not import the report).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperNumber:
    """One reported number: its value, unit, meaning and place in the paper."""

    name: str
    value: float
    unit: str
    what: str
    source: str

    def text(self) -> str:
        """The number with its unit, as the paper gives it (e.g. ``'130 Hz'``)."""
        return f"{self.value:g} {self.unit}".strip()

    def cite(self) -> str:
        """The number with its unit and its place in the paper: ``'130 Hz (Fig. 13)'``."""
        return f"{self.text()} ({self.source})"


_ROWS = (
    # Sec. 5.1, Fig. 13: the frequency response with and without the joint
    ("linear_resonance", 242.0, "Hz", "resonance of the linear system, rings fixed",
     "Eq. (24), Sec. 5.1"),
    ("primary_resonance", 130.0, "Hz", "primary resonance of the joint system", "Fig. 13"),
    ("superharmonic_peak", 66.0, "Hz", "large component below the primary resonance "
     "(superharmonic)", "Fig. 13"),
    ("subharmonic_peak", 254.0, "Hz", "large component above the primary resonance "
     "(1/2 subharmonic)", "Fig. 13"),
    ("jump_low", 412.0, "Hz", "lower jump of the frequency response", "Fig. 13"),
    ("jump_high", 463.0, "Hz", "upper jump of the frequency response", "Fig. 13"),
    # Fig. 14: the jump in time
    ("fig14_before", 462.8, "Hz", "frequency at which the payload is on the upper branch",
     "Fig. 14, Sec. 5.1"),
    ("fig14_after", 462.9, "Hz", "frequency at which it jumps to the lower branch",
     "Fig. 14, Sec. 5.1"),
    # Fig. 12: time responses
    ("fig12a", 60.0, "Hz", "time response with a 2nd harmonic", "Fig. 12a"),
    ("fig12b", 120.0, "Hz", "time response with a 1/2 subharmonic", "Fig. 12b"),
    ("fig12c", 300.0, "Hz", "time response with a 1/2 subharmonic", "Fig. 12c"),
    ("fig12d", 500.0, "Hz", "time response with no obvious multiharmonic", "Fig. 12d"),
    # Sec. 5.2: self-locking
    ("friction_coefficient", 0.125, "", "friction coefficient mu of the self-locking "
     "statement", "Sec. 5.2, Table 1"),
    ("self_lock_angle", 7.1, "deg", "largest wedge angle that may lead to self-lock",
     "Sec. 5.2"),
    # Sec. 4, Fig. 11: the static test of the scaled joint
    ("static_preload_low", 400.0, "N", "belt preload S of the first static test",
     "Sec. 4.2, Fig. 11a"),
    ("static_preload_high", 700.0, "N", "belt preload S of the second static test",
     "Sec. 4.2, Fig. 11b"),
    ("static_load_low", 9e3, "N", "largest tension load of the first static test",
     "Fig. 11a"),
    ("static_load_high", 15e3, "N", "largest tension load of the second static test",
     "Fig. 11b"),
    # Secs. 5.2-5.3, Figs. 15-16: the parameter studies
    ("wedge_angle_min", 10.0, "deg", "smallest wedge angle alpha of the study", "Fig. 15"),
    ("wedge_angle_max", 20.0, "deg", "largest wedge angle alpha of the study", "Fig. 15"),
    ("preload_min", 10e3, "N", "smallest preload S of the study", "Fig. 16, Sec. 5.3"),
    ("preload_max", 40e3, "N", "largest preload S of the study", "Fig. 16, Sec. 5.3"),
)

#: the table, by name
PAPER: dict[str, PaperNumber] = {r[0]: PaperNumber(*r) for r in _ROWS}


def number(name: str) -> PaperNumber:
    """The entry ``name`` of :data:`PAPER` (a KeyError lists the known names)."""
    try:
        return PAPER[name]
    except KeyError:
        raise KeyError(f"paper number {name!r}: known are {', '.join(PAPER)}") from None


def value(name: str) -> float:
    """The value of the entry ``name`` of :data:`PAPER`."""
    return number(name).value


def of_target(name: str, target: float) -> PaperNumber | None:
    """The paper's number a calibration target ``name`` stands for: the entry of that
    name, else the one entry of that value in Hz (``jump_412`` is ``jump_low``)."""
    if name in PAPER:
        return PAPER[name]
    same = [p for p in PAPER.values() if p.unit == "Hz" and p.value == target]
    return same[0] if len(same) == 1 else None


def jumps_hz() -> tuple[float, float]:
    """The paper's two jump frequencies of Fig. 13 (Hz), lower first."""
    return value("jump_low"), value("jump_high")


def fig12_hz() -> tuple[float, ...]:
    """The four frequencies of the time responses of Fig. 12 (Hz)."""
    return tuple(value(k) for k in ("fig12a", "fig12b", "fig12c", "fig12d"))


def rows() -> list[tuple[str, str, str, str]]:
    """The table as (name, value with unit, what, source), for the report."""
    return [(p.name, p.text(), p.what, p.source) for p in PAPER.values()]
