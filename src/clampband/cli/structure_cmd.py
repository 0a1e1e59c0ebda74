"""``clampband structure``: inspect and reduce payload and adapter models."""

from __future__ import annotations

import click

from .options import PathType, check_writable, emit_json, info


@click.group("structure")
def structure_group():
    """Payload and adapter structures (.npz, .toml or a built-in example name)."""


@structure_group.command("info")
@click.argument("source", metavar="FILE|EXAMPLE")
@click.option("--modes", type=int, default=6, show_default=True, help="Modes listed.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
def info_command(source, modes, as_json):
    """DOFs, interface, mass and first modes (free, and with the interface fixed)."""
    from .. import api

    if not 1 <= modes <= 1000:
        raise click.BadParameter(f"--modes {modes}: allowed 1..1000")
    from . import in_worker

    # a large structure: seconds of dense linear algebra; Ctrl-C is answered meanwhile
    d = in_worker(lambda: api.load_structure(source).summary(modes))
    if as_json:
        emit_json(d)
        return
    click.echo(f"{d['name']}: {d['n_dofs']} DOFs, mass {d['mass_kg']:.6g} kg, damping "
               f"{d['damping']}")
    click.echo(f"interface: {', '.join(d['interface'])}"
               + (f"; base: {', '.join(d['base'])}" if d["base"] else ""))
    click.echo("free modes (Hz): " + ", ".join(f"{f:.5g}" for f in d["free_modes_hz"]))
    click.echo("interface fixed (Hz): " + ", ".join(f"{f:.5g}" for f in
                                                    d["fixed_interface_modes_hz"]))


@structure_group.command("reduce")
@click.argument("source", metavar="FILE|EXAMPLE")
@click.option("--modes", type=int, required=True, help="Fixed-interface modes kept.")
@click.option("--out", "out_path", type=PathType(dir_okay=False), required=True,
              help="The reduced structure (.npz).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@click.option("--quiet", is_flag=True, help="No progress output.")
def reduce_command(source, modes, out_path, as_json, quiet):
    """Craig-Bampton reduction: interface (and base) DOFs and MODES fixed-interface modes."""
    from .. import api

    if not out_path.lower().endswith(".npz"):
        raise click.BadParameter(f"--out {out_path}: use a .npz file name")
    check_writable(out_path, "--out")
    from . import in_worker

    # seconds of dense linear algebra (checking and reducing a large structure): Ctrl-C is
    # answered meanwhile
    red = in_worker(api.reduce_structure, source, modes)
    api.save_structure(red.structure, out_path)
    d = red.summary()
    if as_json:
        emit_json(d)
        return
    info(quiet, f"wrote {out_path}: {d['reduced_dofs']} DOFs")
    click.echo(f"kept {d['modes_kept']} fixed-interface modes up to "
               f"{max(d['mode_frequencies_hz'], default=0.0):.5g} Hz; effective mass captured "
               f"{d['effective_mass_fraction']:.2%} of {d['interior_effective_mass_kg']:.6g} kg")


COMMANDS = [structure_group]
