"""Features of a frequency response that the paper reports (Fig. 13, 15)."""

from __future__ import annotations

from .frf import FrequencyResponse


def local_peak(frf: FrequencyResponse, f_lo: float, f_hi: float, direction: str = "up",
               period_multiple: int | None = None) -> tuple[float, float]:
    """Largest interior local maximum of a sweep's amplitude within ``[f_lo, f_hi]``.

    A local maximum is a point higher than both neighbours on the sweep grid
    (the rising flank of a larger resonance is not one). With
    ``period_multiple`` only points of that period count. Returns
    ``(nan, nan)`` when there is none.
    """
    f = frf.frequency_hz
    a = frf.ascending(direction, "amplitude")
    k = frf.ascending(direction, "period_multiple")
    best = (float("nan"), float("nan"))
    for i in range(1, len(f) - 1):
        if not (f_lo <= f[i] <= f_hi) or not (a[i] > a[i - 1] and a[i] > a[i + 1]):
            continue
        if period_multiple is not None and k[i] != period_multiple:
            continue
        if not (a[i] <= best[1]):
            best = (float(f[i]), float(a[i]))
    return best


def subharmonic_ranges(frf: FrequencyResponse, direction: str = "up") -> list[tuple[float, float]]:
    """Frequency intervals where the response has period multiple k > 1."""
    f = frf.frequency_hz
    k = frf.ascending(direction, "period_multiple")
    out, start = [], None
    for i, flag in enumerate(k > 1):
        if flag and start is None:
            start = i
        if start is not None and (not flag or i == len(k) - 1):
            end = i if flag else i - 1
            out.append((float(f[start]), float(f[end])))
            start = None
    return out
