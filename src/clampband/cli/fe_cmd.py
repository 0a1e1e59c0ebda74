"""``clampband fe identify``: FE parameter identification with gmsh + CalculiX (Sec. 3)."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import click

from .options import PathType, emit_json, info, parameter_options

#: the file that marks ``DIR/ccx`` as a run this command wrote (the next run replaces it)
RUN_MARK = ".clampband-fe-run"


def _is_own_run(run: Path) -> bool:
    """A folder this command wrote: marked, and not a link (a link is never ours, even to
    a marked run: its target lies outside what we wrote)."""
    return run.is_dir() and not run.is_symlink() and (run / RUN_MARK).is_file()


def _replace_run(work: Path, final: Path) -> None:
    """Move the finished run ``work`` to ``final``, in place of a previous run of ours.

    The folder is checked again here, not only before the run (minutes earlier): one put
    there meanwhile that is not ours is left as it is, and the run stays in ``work``,
    named in the error (one line, exit 1)."""
    old = None
    if final.exists() or final.is_symlink():
        refused = OSError(f"{final}: replaced during the run by something that is not a run "
                          f"of clampband fe identify; left as it is, this run is in {work}")
        if final.is_symlink() or not final.is_dir():
            raise refused
        # a folder: moved aside first, checked after, so that the check is of the very
        # folder that would be removed (no moment between them for a swap)
        old = Path(tempfile.mkdtemp(prefix=".old-ccx-", dir=final.parent))
        final.rename(old)
        if not _is_own_run(old):
            old.rename(final)
            raise refused
    work.rename(final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)  # the previous run of ours, moved aside


def _check_run_folder(out_dir) -> None:
    """Refuse (one line, exit 2) an ``--out`` whose ``ccx`` folder this command did not write:
    the finished run replaces ``DIR/ccx``, and only a run of its own may be replaced."""
    if not out_dir:
        return
    run = Path(out_dir) / "ccx"
    if (run.exists() or run.is_symlink()) and not _is_own_run(run):
        raise click.BadParameter(f"{out_dir}: its 'ccx' is not a run of clampband fe identify "
                                 f"(no {RUN_MARK}), and the run would replace it; move it or "
                                 "choose another folder", param_hint="--out")


@click.group("fe")
def fe_group():
    """Finite-element model of the joint section (gmsh + CalculiX), Sec. 3."""


@fe_group.command("identify")
@parameter_options
@click.option("--mesh-size", "mesh_size", type=float, default=None,
              help="Element size H at the wedge and joint contact faces (m); default 2e-3 "
                   "(within 2 % of a fine mesh, docs/fe.md). Smaller is finer.")
@click.option("--grading", type=float, default=None,
              help="Bulk element size as a multiple of H (default 2); 1 gives a uniform mesh, "
                   "e.g. the fine reference --mesh-size 0.75e-3 --grading 1.")
@click.option("--out", "out_dir", type=PathType(file_okay=False),
              help="Directory for the CalculiX files (run/) and results "
                   "(fe_identify.json, fe_increments.nc, identified_contact.json/.nc).")
@click.option("--plot", "plot", is_flag=True,
              help="Write the Fig. 7 / Fig. 8 analogues (fe_identify.png in --out, else "
                   "in the current directory).")
@click.option("--load-fraction", type=float, default=0.9, show_default=True,
              help="Peak axial load as a fraction of the rigid-wedge slip capacity T_max.")
@click.option("--load", "load_N", type=float, default=None,
              help="Peak axial load T in tension and compression (N); overrides "
                   "--load-fraction.")
@click.option("--cycles", type=int, default=1, show_default=True,
              help="Load cycles (tension load/unload, compression load/unload).")
@click.option("--increments", type=int, default=8, show_default=True,
              help="Increments per load step.")
@click.option("--penalty", type=float, default=1e14, show_default=True,
              help="Contact penalty stiffness (Pa/m).")
@click.option("--threads", type=click.IntRange(1, 2), default=1, show_default=True,
              help="CalculiX threads (OMP_NUM_THREADS).")
def identify_command(params, as_json, quiet, mesh_size, grading, out_dir, plot, load_fraction,
                     load_N, cycles, increments, penalty, threads):
    """Identify R_f(z_r), r_c(z_r), f_n, f_f and k_p from a CalculiX run (Figs. 7, 8)."""
    from ..fe.deck import LoadProgram
    from ..fe.geometry import FEGeometry, build_section
    from ..fe.identify import DEFAULT_GRADING, DEFAULT_MESH_SIZE, default_program, identify
    from ..fe.mesh import check_mesh_settings
    from ..fe.run import find_ccx
    from ..io import atomic_write, dumps, save_dataset

    mesh_size = DEFAULT_MESH_SIZE if mesh_size is None else mesh_size
    grading = DEFAULT_GRADING if grading is None else grading
    # bad input first (exit 2, also without CalculiX): mesh settings and a joint the FE
    # section cannot be built for
    check_mesh_settings(mesh_size, grading)
    build_section(params, FEGeometry())
    from .options import check_writable

    check_writable(out_dir, "--out", folder=True)
    _check_run_folder(out_dir)
    if plot and not out_dir:
        check_writable("fe_identify.png", "--plot")
    find_ccx()  # fail early, one line, before meshing
    if load_N is not None:
        if not (load_N > 0):
            raise click.BadParameter(f"--load {load_N}: must be > 0 N")
        prog = LoadProgram(T_max=load_N, C_max=load_N, cycles=cycles, increments=increments,
                           penalty=penalty)
    else:
        prog = default_program(params, load_fraction, cycles=cycles, increments=increments,
                               penalty=penalty)
    out = Path(out_dir) if out_dir else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        work = Path(tempfile.mkdtemp(prefix=".partial-", dir=out))
        (work / RUN_MARK).write_text("a clampband fe identify run: replaced by the next one\n")
    else:
        work = None
    result = identify(params, mesh_size, grading=grading, program=prog, workdir=work,
                      threads=threads,
                      progress=lambda m: info(quiet, m))
    summary = result.summary()
    law = result.identified()
    if out is not None:
        # move the finished run in place of a previous one (marked as ours: checked
        # before the run); the partial dir of a failed run stays, named in the error
        final = out / "ccx"
        _replace_run(work, final)
        result.workdir = str(final)
        atomic_write(out / "fe_identify.json", lambda tmp: tmp.write_text(dumps(result.to_json())))
        save_dataset(result.to_xarray(), out / "fe_increments.nc")
        law.save(out / "identified_contact.json")
        law.save(out / "identified_contact.nc")
    if plot:
        import matplotlib

        matplotlib.use("Agg")
        path = str((out or Path(".")) / "fe_identify.png")
        from .options import save_figure

        save_figure(result.plot(), path)  # atomically: no partial file on failure
        info(quiet, f"figure written to {path}")
    payload = {
        "ccx_version": summary["ccx_version"],
        "achieved_preload_N": summary["achieved_preload_N"],
        "requested_preload_N": summary["requested_preload_N"],
        "k_p_fe": summary["k_p_fe"],
        "k_p_eq14": summary["k_p_eq14"],
        "K_tension_fe_N_per_m": summary["K_tension_fe_N_per_m"],
        "K_tension_eq23_N_per_m": summary["K_tension_eq23_N_per_m"],
        "z_r_m": result.z_r, "R_f_m": result.R_f, "r_c_m": result.r_c,
        "T_N": result.T, "f_n_N_per_m": result.f_n, "f_f_N_per_m": result.f_f,
        "phase": result.phase,
        "summary": {k: v for k, v in summary.items() if k not in ("calibration",)},
        "out_dir": str(out) if out else None,
    }
    if as_json:
        emit_json(payload)
        return
    s = summary
    click.echo(f"CalculiX {s['ccx_version']}, mesh H = {mesh_size:g} m at the contacts, "
               f"grading {grading:g} ({s['n_elements']} elements)")
    click.echo(f"  preload S: requested {s['requested_preload_N']:.6g} N, achieved "
               f"{s['achieved_preload_N']:.6g} N (belt stress), "
               f"{s['achieved_preload_from_contact_N']:.6g} N (contact force)")
    click.echo(f"  k_p: FE {s['k_p_fe']:.4g} N/m, Eq. (14) {s['k_p_eq14']:.4g} N/m")
    click.echo(f"  tension stiffness dT/dZ_R: FE {s['K_tension_fe_N_per_m']:.4g} N/m, "
               f"Eq. (23) {s['K_tension_eq23_N_per_m']:.4g} N/m")
    click.echo(f"  equilibrium residual {s['equilibrium_residual_max_rel']:.2e} of the load; "
               f"tension hysteresis {s['hysteresis_tension']:.3g}; cycle change "
               f"{s['cycle_change']:.3g}")
    eff = s["identified_effective"]
    click.echo(f"  effective constants: R_f = {eff['R_f']:.6g} m (R_f0 = {params.Rf0:g}), "
               f"r_c = {eff['r_c']:.4g} m, k_p = {eff['k_p']:.4g} N/m")
    click.echo(f"{'phase':<22} {'T [N]':>11} {'z_r [m]':>11} {'R_f [m]':>9} {'r_c [m]':>10} "
               f"{'f_n [N/m]':>10} {'f_f [N/m]':>10}")
    for i in range(result.T.size):
        click.echo(f"{result.phase[i]:<22} {result.T[i]:11.4g} {result.z_r[i]:11.4g} "
                   f"{result.R_f[i]:9.6f} {result.r_c[i]:10.4g} {result.f_n[i]:10.4g} "
                   f"{result.f_f[i]:10.4g}")


COMMANDS = [fe_group]
