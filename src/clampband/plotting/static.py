"""The static load-displacement curve, Fig. 11."""

from __future__ import annotations

from .common import new_axes


def plot_static(result, ax=None, extensometer: bool = True, label: str | None = None):
    """Axial force against relative axial displacement, Fig. 11."""
    ax = new_axes(ax)
    S = result.params.S
    name = label or f"S = {S / 1e3:g} kN"
    ax.plot(result.Z_R * 1e3, result.T / 1e3, "-", lw=1.8, label=f"Eq. (23), {name}")
    if extensometer:
        ax.plot(result.Z_R_extensometer * 1e3, result.T / 1e3, "--", lw=1.2,
                label=f"extensometer reading, {name}")
    ax.axhline(result.slip_capacity_N / 1e3, color="0.5", lw=0.8, ls=":")
    ax.text(ax.get_xlim()[0], result.slip_capacity_N / 1e3, " T_max", va="bottom",
            color="0.4", fontsize=8)
    ax.axvline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel("relative axial displacement Z_R (mm)")
    ax.set_ylabel("axial force T (kN)")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    return ax
