"""``clampband params``: the parameter set, its sources and the derived coefficients."""

from __future__ import annotations

import click

from ..coefficients import derive
from ..model.excitation import EXCITATION_FIELDS, PAPER_EXCITATION
from ..parameters import FIELDS, JointParameters
from .options import emit_json, parameter_options

#: the paper's baseline values, which the documented sources give
BASELINE = JointParameters().to_dict()

DERIVED_KEYS = ("A", "I_r", "I_p", "beta", "m", "m_r", "k_s", "k_r", "k_p", "r0", "t_r", "t_f",
                "c", "c_r_open", "c_r_closed")
DERIVED_UNITS = {"A": "m^2", "I_r": "m^4", "I_p": "m^4", "beta": "1/m", "m": "kg/m",
                 "m_r": "kg", "k_s": "N/m^2", "k_r": "N/m", "k_p": "N/m", "r0": "m", "t_r": "m",
                 "t_f": "m", "c": "N s/m^2", "c_r_open": "N s/m", "c_r_closed": "N s/m"}


def source_of(name: str, value: float) -> str:
    """Where ``value`` of parameter ``name`` comes from: its documented source when it is the
    default (the paper's baseline), else this run's setting beside the source's value."""
    f, default = FIELDS[name], BASELINE[name]
    if float(value) == default:
        return f.source
    return f"this run's value (preset, --config or --set); {f.source}: {default:g}"


def summary(params, excitation=PAPER_EXCITATION) -> dict:
    c = derive(params)
    d = c.to_dict()
    info = EXCITATION_FIELDS["Z_H"]
    return {
        "parameters": params.to_dict(),
        "excitation": {"Z_H": excitation.amplitude_m, "unit": info.unit,
                       "description": info.description, "source": info.source},
        "units": {k: f.unit for k, f in FIELDS.items()},
        "sources": {k: source_of(k, v) for k, v in params.to_dict().items()},
        "derived": {k: d[k] for k in DERIVED_KEYS},
        "checks": {
            "self_lock_angle_deg": c.self_lock_angle_deg,
            "slip_capacity_N": c.slip_capacity_N,
            "linear_resonance_hz": c.linear_resonance_hz,
            "linear_resonance_paper_convention_hz": c.linear_resonance_paper_hz,
        },
    }


@click.command("params")
@parameter_options
def params_command(params, as_json, quiet, excitation):
    """Print the parameters (units, sources), the base excitation and the derived
    coefficients."""
    s = summary(params, excitation)
    if as_json:
        emit_json(s)
        return
    click.echo("Parameters (SI units; alpha in degrees)")
    for k, v in s["parameters"].items():
        f = FIELDS[k]
        click.echo(f"  {k:<5} = {v:<12.6g} {f.unit:<7} {f.description}  "
                   f"[{s['sources'][k]}]")
    e = s["excitation"]
    click.echo("Base excitation z_H = Z_H sin(2 pi f t) (not a joint parameter; --set Z_H=...)")
    click.echo(f"  Z_H   = {e['Z_H']:<12.6g} {e['unit']:<7} {e['description']}  [{e['source']}]")
    click.echo("Derived coefficients (per unit circumference)")
    for k, v in s["derived"].items():
        click.echo(f"  {k:<10} = {v:.6g} {DERIVED_UNITS[k]}")
    ch = s["checks"]
    click.echo("Checks")
    click.echo(f"  self-locking angle arctan(mu) = {ch['self_lock_angle_deg']:.3f} deg")
    click.echo(f"  slip capacity T_max            = {ch['slip_capacity_N']:.6g} N")
    click.echo(f"  linear resonance, Eq. (24)     = {ch['linear_resonance_hz']:.2f} Hz "
               f"(k_s/2 as printed; the paper's 242 Hz is k_s: "
               f"{ch['linear_resonance_paper_convention_hz']:.2f} Hz, see ERRATA)")


COMMANDS = [params_command]
