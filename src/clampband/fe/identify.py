"""FE parameter identification of Sec. 3: preload, load cycles, contact resultants.

:func:`identify` meshes the section, calibrates the belt temperature change
to the requested belt tension ``S`` (one preload-only run, then a linear
correction of ``delta_T``), runs the load cycles of Sec. 3.1 and extracts
per converged increment:

- ``z_r``: axial displacement of the shell mid-surface node at the flange
  (``r = R0``, ``z = t0``) relative to the joint plane -- Eq. (10)'s ``z_r``;
- the wedge contact resultant (V-segment on flange) ``F_v`` (axial, down),
  ``F_h`` (radial, inward), its normal and friction parts ``f_n``, ``f_f``
  (Eq. (17) decomposition at the angle ``alpha``) and acting radius ``R_f``;
- the ring-to-ring force ``F_c`` and ``r_c = R1 - r_acting`` (Eq. (2), Fig. 7);
- the belt tension, from the belt hoop stresses and, independently, from the
  belt-to-V-segment contact force;
- the equilibrium residual ``T - (F_v - F_c)`` (Eq. (5): ``f_c = f_v - p_t``).

Forces ``F_*`` are full-circumference values (N; CalculiX's 2-degree slice
times 180); ``f_*`` are per unit length of the shell mid-surface
circumference ``2 pi R0`` (N/m), the convention of ``p_t = T / (2 pi R0)``.
Acting points come from CalculiX's resultant force and moment (``CF``), not
from integrating extrapolated nodal pressures.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..coefficients import contact_stiffness_k_p, derive, slip_capacity_T_max
from ..errors import InputError
from ..parameters import JointParameters, ParameterError
from .deck import PAIRS, LoadProgram, initial_delta_T, write_deck
from .geometry import FEGeometry, build_section
from .identified import IdentifiedContact
from .mesh import Mesh, mesh_section
from .parse import DatFile, parse_dat
from .run import CalculixError, StaRow, ccx_version, find_ccx, run_ccx

SLICE = 180.0  # a CalculiX axisymmetric result is a 2-degree slice of the 360
JOB = "joint"

#: default mesh: size H at the wedge and joint contact faces, growing to GRADING * H in
#: the bulk (docs/fe.md: within 1.4 % of a uniform 0.75 mm mesh at a fifth of the CPU time)
DEFAULT_MESH_SIZE = 2e-3
DEFAULT_GRADING = 2.0
#: default load program of `clampband fe identify`: one cycle (the second changes z_r by
#: 1e-4 of its range), 8 increments per step
DEFAULT_CYCLES = 1
DEFAULT_INCREMENTS = 8


@dataclass
class FEResult:
    """Per-increment results of one FE run, with its inputs.

    Arrays are indexed by converged increment (preload first). Units: N for
    the full-circumference forces ``F_*``, N/m for ``f_*``, m for lengths.
    """

    params: JointParameters
    geometry: FEGeometry
    program: LoadProgram
    mesh_size: float
    n_elements: int
    n_nodes: int
    ccx_version: str
    delta_T: float
    step: np.ndarray
    increment: np.ndarray
    phase: list[str]
    cycle: np.ndarray
    T: np.ndarray
    z_r: np.ndarray
    F_v: np.ndarray
    F_h: np.ndarray
    F_c: np.ndarray
    F_block: np.ndarray
    f_n: np.ndarray
    f_f: np.ndarray
    R_f: np.ndarray
    r_c: np.ndarray
    S_belt: np.ndarray
    S_belt_contact: np.ndarray
    workdir: str | None = None
    calibration: list[dict] = field(default_factory=list)
    grading: float = 1.0

    # -- derived quantities -------------------------------------------------
    @property
    def f_v(self) -> np.ndarray:
        return self.F_v / (2 * math.pi * self.params.R0)

    @property
    def f_c(self) -> np.ndarray:
        return self.F_c / (2 * math.pi * self.params.R0)

    @property
    def achieved_preload(self) -> float:
        """Belt tension at the end of the preload step (N)."""
        return float(self.S_belt[self._preload_end()])

    def _preload_end(self) -> int:
        idx = np.nonzero(self.step == 1)[0]
        return int(idx[-1])

    def equilibrium_residual(self) -> np.ndarray:
        """``T - (F_v - F_c)`` at each increment (N): axial balance of the ring."""
        return self.T - (self.F_v - self.F_c)

    def branch(self, phase: str, cycle: int | None = None) -> np.ndarray:
        """Indices of the increments of ``phase`` in ``cycle`` (default: the last),
        with the increment that starts it (the end of the previous step)."""
        cycle = int(self.cycle.max()) if cycle is None else cycle
        idx = [i for i, (ph, c) in enumerate(zip(self.phase, self.cycle))
               if ph == phase and c == cycle]
        if not idx:
            return np.array([], dtype=int)
        return np.array([idx[0] - 1] + idx, dtype=int)

    def _slope(self, phase: str, lo: float, hi: float) -> float:
        """Least-squares ``dT / dZ_R`` over ``lo <= |T|/T_ref <= hi`` of a branch (N/m)."""
        b = self.branch(phase)
        ref = self.program.T_max if phase.startswith("tension") else self.program.C_max
        if b.size < 3 or ref <= 0:
            return math.nan
        sel = b[(np.abs(self.T[b]) >= lo * ref - 1e-9) & (np.abs(self.T[b]) <= hi * ref + 1e-9)]
        if sel.size < 2:
            return math.nan
        Z = 2.0 * self.z_r[sel]
        if np.ptp(Z) <= 0:
            return math.inf
        return float(np.polyfit(Z, self.T[sel], 1)[0])

    def stiffness(self) -> dict[str, float]:
        """FE stiffnesses against Eqs. (14) and (23).

        ``K_tension``: ``dT/dZ_R`` on the upper half of the tension loading
        branch (open, slipping joint), against Eq. (23)'s
        ``2 pi R0 k_r / (2 r0)``. ``K_compression``: the same on the compression
        loading branch (full contact); inverting Eq. (23) there,
        ``k_p = 2 r0 K / (2 pi R0) - k_r``, compared with Eq. (14).
        """
        c = derive(self.params)
        circ = 2 * math.pi * self.params.R0
        K_t = self._slope("tension-loading", 0.5, 1.0)
        K_c = self._slope("compression-loading", 0.3, 1.0)
        k_p_fe = 2 * c.r0 * K_c / circ - c.k_r if math.isfinite(K_c) else math.nan
        return {
            "K_tension_fe_N_per_m": K_t,
            "K_tension_eq23_N_per_m": circ * c.k_r / (2 * c.r0),
            "K_compression_fe_N_per_m": K_c,
            "K_compression_eq23_N_per_m": circ * (c.k_r + c.k_p) / (2 * c.r0),
            "k_p_fe": k_p_fe,
            "k_p_eq14": contact_stiffness_k_p(self.params),
            "k_r": c.k_r,
        }

    def hysteresis(self, kind: str = "tension") -> float:
        """Largest gap between loading and unloading ``z_r`` at equal load, over the
        ``z_r`` range of the cycle (-): 0 without friction."""
        up = self.branch(f"{kind}-loading")
        down = self.branch(f"{kind}-unloading")
        if up.size < 2 or down.size < 2:
            return math.nan
        Tu, zu = np.abs(self.T[up]), self.z_r[up]
        Td, zd = np.abs(self.T[down])[::-1], self.z_r[down][::-1]
        grid = np.linspace(0.0, min(Tu.max(), Td.max()), 21)
        diff = np.interp(grid, Td, zd) - np.interp(grid, Tu, zu)
        rng = np.ptp(self.z_r[self.step > 1]) or 1.0
        return float(np.max(np.abs(diff)) / rng)

    def cycle_change(self) -> float:
        """Change of ``z_r`` between the last two cycles at equal step fraction,
        over the ``z_r`` range (-); NaN with one cycle. Small = stable cycle."""
        n = int(self.cycle.max()) if self.cycle.size else 0
        if n < 2:
            return math.nan
        diffs = []
        for ph in ("tension-loading", "tension-unloading", "compression-loading",
                   "compression-unloading"):
            a, b = self.branch(ph, n - 1), self.branch(ph, n)
            if a.size and b.size:
                fa = np.linspace(0, 1, a.size)
                fb = np.linspace(0, 1, b.size)
                diffs.append(np.max(np.abs(np.interp(fb, fa, self.z_r[a]) - self.z_r[b])))
        rng = np.ptp(self.z_r[self.step > 1]) or 1.0
        return float(max(diffs) / rng) if diffs else math.nan

    def identified(self) -> IdentifiedContact:
        """The tabulated law ``R_f(z_r), r_c(z_r)`` from the last tension loading branch
        and ``k_p`` from the compression branch (:class:`IdentifiedContact`)."""
        b = self.branch("tension-loading")
        z, Rf, rc = self.z_r[b], self.R_f[b], self.r_c[b]
        order = np.argsort(z)
        z, Rf, rc = z[order], Rf[order], rc[order]
        keep = np.concatenate([[True], np.diff(z) > 1e-12])
        st = self.stiffness()
        k_p = st["k_p_fe"] if math.isfinite(st["k_p_fe"]) and st["k_p_fe"] >= 0 else st["k_p_eq14"]
        return IdentifiedContact(
            z_r=z[keep], R_f=Rf[keep], r_c=rc[keep], k_p=float(k_p),
            k_p_eq14=st["k_p_eq14"], Rf0=self.params.Rf0,
            meta={"source": "clampband fe identify (CalculiX)", "ccx_version": self.ccx_version,
                  "mesh_size_m": self.mesh_size, "branch": "tension-loading, last cycle",
                  "parameters": self.params.to_dict(), "T_max_N": self.program.T_max,
                  "k_p_source": "fe" if k_p == st["k_p_fe"] else "eq14"})

    def summary(self) -> dict:
        st = self.stiffness()
        res = self.equilibrium_residual()
        scale = max(self.program.T_max, self.program.C_max, 1.0)
        return {
            "ccx_version": self.ccx_version,
            "mesh_size_m": self.mesh_size,
            "mesh_grading": self.grading,
            "n_elements": self.n_elements,
            "n_nodes": self.n_nodes,
            "requested_preload_N": self.params.S,
            "achieved_preload_N": self.achieved_preload,
            "achieved_preload_from_contact_N": float(self.S_belt_contact[self._preload_end()]),
            "delta_T_K": self.delta_T,
            "calibration": self.calibration,
            "T_max_N": self.program.T_max,
            "C_max_N": self.program.C_max,
            "cycles": self.program.cycles,
            "slip_capacity_rigid_wedge_N": slip_capacity_T_max(self.params),
            **st,
            "equilibrium_residual_max_rel": float(np.max(np.abs(res)) / scale),
            "hysteresis_tension": self.hysteresis("tension"),
            "cycle_change": self.cycle_change(),
            "z_r_after_preload_m": float(self.z_r[self._preload_end()]),
            "identified_effective": self.identified().effective(),
        }

    def to_json(self) -> dict:
        out = self.summary()
        out.update({
            "step": self.step, "increment": self.increment, "phase": list(self.phase),
            "cycle": self.cycle, "T_N": self.T, "z_r_m": self.z_r,
            "F_v_N": self.F_v, "F_h_N": self.F_h, "F_c_N": self.F_c,
            "f_n_N_per_m": self.f_n, "f_f_N_per_m": self.f_f,
            "R_f_m": self.R_f, "r_c_m": self.r_c, "S_belt_N": self.S_belt,
            "workdir": self.workdir,
        })
        return out

    def to_xarray(self):
        import xarray as xr

        def v(a, units, name):
            return ("increment", np.asarray(a), {"units": units, "long_name": name})

        return xr.Dataset(
            {"z_r": v(self.z_r, "m", "axial displacement at the shell mid-surface, Eq. (10)"),
             "T": v(self.T, "N", "applied axial load"),
             "F_v": v(self.F_v, "N", "axial wedge force on the flange"),
             "F_h": v(self.F_h, "N", "radial wedge force on the flange"),
             "F_c": v(self.F_c, "N", "ring-to-ring contact force"),
             "f_n": v(self.f_n, "N/m", "normal wedge contact force per unit length, Eq. (17)"),
             "f_f": v(self.f_f, "N/m", "friction force per unit length, Eq. (17)"),
             "R_f": v(self.R_f, "m", "acting radius of the wedge force"),
             "r_c": v(self.r_c, "m", "acting point of f_c from R1"),
             "S_belt": v(self.S_belt, "N", "belt tension"),
             "step": v(self.step, "1", "CalculiX step"),
             "cycle": v(self.cycle, "1", "load cycle (0: preload)"),
             "phase": ("increment", np.array(self.phase, dtype=str))},
            attrs={k: (v if isinstance(v, int | float | str) else str(v))
                   for k, v in self.summary().items() if not isinstance(v, dict | list)},
        )

    def plot(self, ax=None, path=None):
        """Without ``ax``: the Fig. 7 and Fig. 8 analogues in one Figure; with ``ax``: the
        load-displacement curve ``T(Z_R)``, into that axes.

        Saves to ``path`` when given (.png, .svg or .pdf) and returns the
        :class:`matplotlib.figure.Figure`.
        """
        from ..plotting.common import finish
        from ..plotting.fe import plot_fe_identification, plot_fe_load_displacement

        if path is not None and str(path).rsplit(".", 1)[-1].lower() not in ("png", "svg",
                                                                              "pdf"):
            raise InputError(f"plot file '{path}': use .png, .svg or .pdf")
        if ax is not None:
            return finish(plot_fe_load_displacement(self, ax), path)
        return finish(plot_fe_identification(self), path)


def default_program(p: JointParameters, load_fraction: float = 0.8, **kw) -> LoadProgram:
    """Load program with ``T_max = C_max = load_fraction * T_max(rigid wedge)`` (N).

    Cycles and increments default to those of ``clampband fe identify``
    (:data:`DEFAULT_CYCLES`, :data:`DEFAULT_INCREMENTS`); ``kw`` go to
    :class:`~clampband.fe.deck.LoadProgram`.
    """
    if not (0 < load_fraction <= 1.2):
        raise ParameterError(f"load fraction {load_fraction} must be in (0, 1.2]")
    T = load_fraction * slip_capacity_T_max(p)
    kw.setdefault("cycles", DEFAULT_CYCLES)
    kw.setdefault("increments", DEFAULT_INCREMENTS)
    kw.setdefault("T_max", T)
    kw.setdefault("C_max", kw["T_max"])
    return LoadProgram(**kw)


def belt_tension(dat: DatFile, time: float, mesh: Mesh) -> float:
    """Belt tension ``S`` from the belt hoop stresses at ``time`` (N).

    ``S = 2 sum_e mean_e(sigma_hoop) A_e`` over the modelled half belt; the
    element mean uses the Gauss weights of the 27-point rule of the expanded
    CAX8 (plain mean otherwise).
    """
    blk = dat.block("stresses", "EBELT", time)
    if blk is None:
        return math.nan
    areas = mesh.element_areas("belt")
    w1 = np.array([5.0, 8.0, 5.0])
    w27 = np.einsum("i,j,k->ijk", w1, w1, w1).ravel()
    by_elem: dict[int, list[tuple[int, float]]] = {}
    for row in blk.rows:
        by_elem.setdefault(int(row[0]), []).append((int(row[1]), row[4]))
    total = 0.0
    for e, vals in by_elem.items():
        vals.sort()
        s = np.array([v for _, v in vals])
        mean = float(np.dot(w27, s) / w27.sum()) if s.size == 27 else float(s.mean())
        total += mean * areas[e]
    return 2.0 * total


def _wedge_acting_radius(fm: np.ndarray, p: JointParameters,
                         centroid_normal: np.ndarray | None = None) -> float:
    """Acting radius of the wedge resultant on the contact face (m).

    With the force ``(F_x, F_y)`` on the slave and its moment ``M_z = r F_y - z F_x``
    about the origin, the acting point is where the line of action crosses the
    face: the face through CalculiX's contact centroid ``c`` with its mean normal
    ``n`` (current configuration), ``P = c + s d``, ``d = (n_y, -n_x)``; without
    them, the nominal face ``z = z0 - r tan(alpha)``:
    ``r = (M_z + z0 F_x) / (F_y + tan(alpha) F_x)``.
    """
    Fx, Fy, Mz = fm[0], fm[1], fm[5]
    if centroid_normal is not None and np.hypot(*centroid_normal[3:5]) > 0.5:
        cx, cy, nx, ny = centroid_normal[0], centroid_normal[1], centroid_normal[3], \
            centroid_normal[4]
        dx, dy = ny, -nx
        den = dx * Fy - dy * Fx
        if abs(den) > 1e-12 and (cx > 0):
            return cx + dx * (Mz - cx * Fy + cy * Fx) / den
    ta = math.tan(p.alpha_rad)
    z0 = p.t0 + p.R2 * ta
    den = Fy + ta * Fx
    return (Mz + z0 * Fx) / den if abs(den) > 1e-12 else math.nan


def extract(dat: DatFile, sta: list[StaRow], mesh: Mesh, p: JointParameters,
            prog: LoadProgram) -> dict[str, np.ndarray]:
    """Per-increment quantities from a parsed ``.dat`` (see module text)."""
    table = prog.step_table()
    nsteps = 1 + len(table)
    done = {r.step for r in sta}
    if not sta or max(done) != nsteps:
        last = sta[-1] if sta else None
        raise CalculixError(
            f"CalculiX output incomplete: {len(done)} of {nsteps} steps converged"
            + (f" (last: step {last.step}, increment {last.increment})" if last else ""),
            None, last.step if last else None, last.increment if last else None)
    ca, sa = math.cos(p.alpha_rad), math.sin(p.alpha_rad)
    circ = 2 * math.pi * p.R0
    wedge_slave = "S_" + PAIRS["wedge"][0].upper()
    belt_slave = "S_" + PAIRS["belt"][0].upper()
    joint_slave = "S_" + PAIRS["joint"][0].upper()
    out: dict[str, list] = {k: [] for k in (
        "step", "increment", "phase", "cycle", "T", "z_r", "F_v", "F_h", "F_c", "F_block",
        "f_n", "f_f", "R_f", "r_c", "S_belt", "S_belt_contact")}
    # a tiny closing increment can print the same time as the one before: keep the last
    sta = [r for k, r in enumerate(sta)
           if k + 1 == len(sta) or abs(sta[k + 1].total_time - r.total_time) > 1e-9]
    for row in sta:
        t = row.total_time
        disp = dat.block("displacements", "NZR", t)
        rf = dat.block("total force", "NBLOCK", t)
        w, b, j = (dat.stats(s, t) for s in (wedge_slave, belt_slave, joint_slave))
        if disp is None or rf is None or w is None or b is None or j is None:
            raise CalculixError(f"CalculiX output incomplete at step {row.step}, increment "
                                f"{row.increment} (time {t:g}): a print block is missing",
                                None, row.step, row.increment)
        if row.step == 1:
            phase, cycle, T = "preload", 0, 0.0
        else:
            phase, cycle, T0, T1 = table[row.step - 2]
            T = T0 + (T1 - T0) * min(row.step_time, 1.0)
        fw = w.force_moment
        F_h, F_v = SLICE * fw[0], SLICE * fw[1]  # force of the ring on the V-segment
        fv, fh = F_v / circ, F_h / circ
        F_c = SLICE * j.force_moment[1]
        Mz_j = SLICE * j.force_moment[5]
        r_act = Mz_j / F_c if F_c > 1e-6 * max(abs(F_v), 1.0) else math.nan
        out["step"].append(row.step)
        out["increment"].append(row.increment)
        out["phase"].append(phase)
        out["cycle"].append(cycle)
        out["T"].append(T)
        out["z_r"].append(disp.rows[0][2])
        out["F_v"].append(F_v)
        out["F_h"].append(F_h)
        out["F_c"].append(F_c)
        out["F_block"].append(SLICE * rf.rows[0][1])
        # Eq. (17): (f_h, f_v) = f_n (sin a, cos a) + f_f (-cos a, sin a), inverted with the
        # slave's current mean normal n = -(sin a, cos a) from CalculiX: the flange rotates
        # by psi ~ z_r / DR under load, and the nominal angle would leak f_n into f_f
        if w.centroid_normal is not None and np.hypot(*w.centroid_normal[3:5]) > 0.5:
            nx, ny = w.centroid_normal[3], w.centroid_normal[4]
        else:
            nx, ny = -sa, -ca
        out["f_n"].append(-(fh * nx + fv * ny))
        out["f_f"].append(fh * ny - fv * nx)
        out["R_f"].append(_wedge_acting_radius(fw, p, w.centroid_normal))
        out["r_c"].append(p.R1 - r_act if math.isfinite(r_act) else math.nan)
        out["S_belt"].append(belt_tension(dat, t, mesh))
        # thin ring: hoop force = total radial force / (2 pi); x2 for the half model
        out["S_belt_contact"].append(2.0 * SLICE * b.force_moment[0] / (2 * math.pi))
    res = {k: (np.array(v) if k != "phase" else v) for k, v in out.items()}
    for k in ("z_r", "F_v", "S_belt"):
        if not np.all(np.isfinite(res[k])):
            raise CalculixError(f"CalculiX results contain non-finite {k}", None)
    return res


def _run_case(workdir: Path, p, g, section, mesh, prog, progress, threads):
    write_deck(workdir / f"{JOB}.inp", p, g, section, mesh, prog)
    sta = run_ccx(workdir, JOB, threads=threads, progress=progress)
    try:
        dat = parse_dat(workdir / f"{JOB}.dat")
    except ValueError as exc:
        raise CalculixError(f"CalculiX .dat file unreadable: {exc}", workdir) from None
    try:
        return extract(dat, sta, mesh, p, prog)
    except CalculixError as exc:
        exc.workdir = workdir
        raise CalculixError(f"{exc}; files kept in {workdir}", workdir, exc.step,
                            exc.increment) from None


def identify(p: JointParameters, mesh_size: float = DEFAULT_MESH_SIZE, *,
             grading: float = DEFAULT_GRADING, geometry: FEGeometry | None = None,
             program: LoadProgram | None = None, workdir: str | Path | None = None,
             calibrate: bool = True, preload_tolerance: float = 0.005, threads: int = 1,
             progress: Callable[[str], None] | None = None) -> FEResult:
    """Run the FE identification of Sec. 3 with CalculiX.

    The belt temperature change is calibrated with one preload-only run: its
    belt tension corrects the first estimate linearly (the preload is close to
    proportional to ``delta_T``), and the full run's own preload is checked;
    only if that misses ``S`` by more than ``preload_tolerance`` is ``delta_T``
    corrected once more and the full run repeated.

    Parameters
    ----------
    p : joint parameters (SI, ``alpha`` in degrees); ``S`` is the belt tension (N).
    mesh_size : element size ``H`` at the wedge and joint contact faces (m).
    grading : bulk element size as a multiple of ``H`` (1: uniform mesh; see
        :func:`~clampband.fe.mesh.mesh_section`).
    geometry : FE-only dimensions and materials (:class:`FEGeometry`).
    program : loads and controls (:class:`LoadProgram`); ``delta_T`` is replaced by the
        calibrated value. Default :func:`default_program`.
    workdir : where CalculiX runs and its files stay (``calib0/`` and ``run/``);
        default a temporary directory, removed after success and kept on failure.
    calibrate : correct ``delta_T`` from a preload-only run (else use the estimate).
    preload_tolerance : relative belt-tension error accepted in the full run.
    threads : CalculiX threads (1 or 2).
    progress : called with one-line progress messages (step / increment).

    Raises
    ------
    CalculixNotFound, CalculixError
        No ``ccx``; a run that failed or did not converge (files kept, named).
    """
    find_ccx()
    g = (geometry or FEGeometry()).resolved(p)
    prog = program or default_program(p)
    section = build_section(p, g)
    mesh = mesh_section(section, mesh_size, g, grading=grading)
    say = progress or (lambda _m: None)
    version = ccx_version()
    own_tmp = workdir is None
    root = Path(tempfile.mkdtemp(prefix="clampband-fe-")) if own_tmp else Path(workdir)
    root.mkdir(parents=True, exist_ok=True)
    table = prog.step_table()
    nsteps = 1 + len(table)

    def ccx_progress(label):
        def cb(row: StaRow):
            name = "preload" if row.step == 1 else "cycle {1}, {0}".format(*table[row.step - 2])
            say(f"{label}: step {row.step}/{nsteps if label == 'run' else 1} ({name}), "
                f"increment {row.increment}, {row.iterations} iterations")
        return cb

    def corrected(dT: float, S_got: float, where: Path) -> float:
        if not (S_got > 0):
            raise CalculixError(f"preload calibration gave belt tension {S_got:g} N; "
                                f"files kept in {where}", where)
        # S is close to proportional to delta_T (linear elastic, contact closed)
        return dT * p.S / S_got

    dT = initial_delta_T(p, g)
    calibration = []
    if calibrate and p.S > 0:
        cdir = root / "calib0"
        cdir.mkdir(exist_ok=True)
        cprog = LoadProgram(**{**prog.to_dict(), "delta_T": dT, "preload_only": True})
        res = _run_case(cdir, p, g, section, mesh, cprog, ccx_progress("preload"), threads)
        S_got = float(res["S_belt"][-1])
        calibration.append({"delta_T_K": dT, "S_N": S_got})
        say(f"preload calibration: delta_T = {dT:.4g} K gives S = {S_got:.5g} N "
            f"(target {p.S:.5g} N)")
        if abs(S_got - p.S) > preload_tolerance * p.S:
            dT = corrected(dT, S_got, cdir)
    run_dir = root / "run"
    for attempt in range(2):
        run_dir.mkdir(exist_ok=True)
        fprog = LoadProgram(**{**prog.to_dict(), "delta_T": dT, "preload_only": False})
        res = _run_case(run_dir, p, g, section, mesh, fprog, ccx_progress("run"), threads)
        i_pre = int(np.nonzero(res["step"] == 1)[0][-1])
        S_got = float(res["S_belt"][i_pre])
        if (attempt == 1 or not (calibrate and p.S > 0)
                or abs(S_got - p.S) <= preload_tolerance * p.S):
            break  # the achieved preload is reported either way (summary)
        # rare: the linear correction missed; correct once more from the full run
        calibration.append({"delta_T_K": dT, "S_N": S_got})
        say(f"preload {S_got:.5g} N misses {p.S:.5g} N by more than "
            f"{preload_tolerance:.1%}: correcting delta_T and running again")
        dT = corrected(dT, S_got, run_dir)
    result = FEResult(
        params=p, geometry=g, program=fprog, mesh_size=mesh_size, n_elements=mesh.n_elements,
        n_nodes=len(mesh.nodes), ccx_version=version, delta_T=dT,
        workdir=None if own_tmp else str(root), calibration=calibration, grading=grading, **res)
    if own_tmp:
        shutil.rmtree(root, ignore_errors=True)
    return result
