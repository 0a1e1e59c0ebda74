"""Features of one parameter set: what a study extracts from each analysis.

Three analyses, each a pure function ``(params, method, settings) -> {feature: value}``:

``sweep``
    A coarse stepped-sine sweep (default 20-600 Hz every 5 Hz, up, or up and
    down) with **local refinement**: around each peak the sweep is re-stepped
    every ``refine_step`` Hz (default 0.5 Hz) from the coarse steady state
    just before it, and the peak is placed at the vertex of the parabola
    through the three highest refined points; jumps and the edges of the 1/2
    subharmonic range are re-stepped the same way and located to
    ``refine_step``. Features: primary resonance (frequency, amplitude), the
    superharmonic bump below it, the widest period-2 (1/2 subharmonic)
    range and its peak, the jumps of each sweep direction, the maximum gap
    opening ``Z_R = 2 z_r`` and the slip margin ``T_max - max T(t)``, plus the
    linear resonance of Eq. (24) in both conventions (ERRATA). Opt-in
    (setting ``worst_case = true``; it costs an attractor search per grid
    frequency): the largest stable response over the band among *all*
    coexisting responses (:mod:`clampband.attractors.worst_case`), its
    frequency and period multiple.
``static``
    The Eq. (23) load cycle to ``load_max``: maximum gap, gap at zero load,
    branch compliances and the slip margin ``T_max - load_max``.
``steady``
    Steady states from rest at a list of frequencies (Fig. 16): amplitude,
    mean, period, gap and slip margin per frequency.
``branch``
    Continuation of the period-1 branch over a frequency range
    (:func:`clampband.analysis.branches.frequency_response_branches`, harmonic
    balance by default): primary resonance, folds, period doublings.

The axial joint load of a steady state is ``T(t) = 2 pi Rbar p(t)`` with
``p = (k_s/2)(z - z_H) - k_s z_r`` (Eq. 12 with the symmetric flanges of
Eq. 13), the elastic force the shells carry, per unit length of Eq. (22) times the
length the payload is spread over (one convention:
:func:`clampband.coefficients.dynamic_circumference`); positive is tension.
Every feature has its unit and meaning in :func:`feature_schema`.

Beyond the paper: with structures (a ``payload`` and/or ``adapter``,
:func:`clampband.structures.coupling.coupled_system`) the ``sweep``, ``steady``
and ``branch`` analyses run on the coupled system: ``z`` is the payload's
interface, ``T(t)`` the ring's tension with ``z - u`` (``u`` the adapter's
interface, else ``z_H``), the Eq. (24) features are NaN (they are the rigid
payload's), and ``branch`` continues by harmonic balance with the linear DOFs
condensed. ``static`` (the joint's own load cycle) and the worst-case search
(the paper's model) do not take structures.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..analysis.frf import SweepResult, sweep_jumps
from ..analysis.harmonics import summarise
from ..analysis.stepping import carried_state, stepped_sine
from ..coefficients import derive, dynamic_circumference, linear_resonance_hz
from ..dynamics import DynamicSystem
from ..errors import InputError
from ..model.excitation import harmonic
from ..parameters import JointParameters
from ..solvers.base import get_solver

#: Bump when a feature's definition changes: it is part of every cache key.
FEATURES_VERSION = 2  # 2: failed points NaN and counted; jumps confirmed by re-stepping

ANALYSES = ("sweep", "static", "steady", "branch", "release")

SWEEP_DEFAULTS = {
    "f_min": 20.0,  # Hz
    "f_max": 600.0,  # Hz
    "step": 5.0,  # Hz, coarse grid
    "refine_step": 0.5,  # Hz, local refinement
    "direction": "up",  # "up" or "both" (jumps of the down sweep, hysteresis)
    "max_jumps": 6,
    "superharmonic_ratio": 0.75,  # search the bump below this fraction of the resonance
    "solver": {},
}
#: opt-in sweep settings of the worst-case feature (largest stable response over the band,
#: an attractor search per frequency with the exact solver); absent from the normalised
#: settings while ``worst_case`` is off, so the cache keys of existing studies do not change
WORST_CASE_DEFAULTS = {
    "worst_case": False,
    "worst_case_samples": 32,  # initial states per frequency
    "worst_case_kmax": 6,  # largest period multiple looked for
    "worst_case_step": None,  # Hz; default: the coarse sweep step
}
STATIC_DEFAULTS = {"load_max": 100e3, "points_per_phase": 200}  # N
STEADY_DEFAULTS = {"freqs": [60.0, 120.0, 300.0, 500.0], "solver": {}}  # Hz
#: the separation shock (clampband.release): its settings and the SRS's
RELEASE_DEFAULTS = {"release_time": 1e-3, "band_mass": 1.8, "vseg_mass": 8.0,
                    "band_modulus": 200e9, "band_area": 6e-5,
                    "flank_stiffness": 2.4e10, "duration": 0.02, "time_step": 1e-6,
                    "Q": 10.0, "srs_min_hz": 100.0, "srs_max_hz": 10e3, "srs_points": 100}
BRANCH_DEFAULTS = {"f_min": 60.0, "f_max": 200.0, "continuation": "hbm", "harmonics": 0,
                   "follow_subharmonics": False, "max_points": 6}


class StudyError(InputError):
    """Bad study input (one-line message)."""


#: Hill modes of the branch analysis on structures (as ``clampband branch --payload``)
BRANCH_HILL_MODES = 4
#: the features a UQ study summarises (histograms, Sobol indices) by default
UQ_FEATURES = ("resonance_hz", "resonance_amplitude_m", "subharmonic_peak_hz", "gap_max_m",
               "slip_margin_N")
STATIC_WITH_STRUCTURES = ("analysis static with --payload/--adapter: the Eq. (23) load cycle "
                          "is the joint's alone (no structure enters it); allowed with "
                          "structures: sweep, steady, branch")


# --- settings ----------------------------------------------------------------------
def normalise_settings(analysis: str, settings: dict | None) -> dict:
    """Defaults merged with ``settings``, checked; the canonical form that is hashed."""
    if analysis not in ANALYSES:
        raise StudyError(f"analysis '{analysis}' is not known; allowed: {', '.join(ANALYSES)}")
    defaults = {"sweep": SWEEP_DEFAULTS, "static": STATIC_DEFAULTS,
                "steady": STEADY_DEFAULTS, "branch": BRANCH_DEFAULTS,
                "release": RELEASE_DEFAULTS}[analysis]
    settings = dict(settings or {})
    allowed = {**defaults, **(WORST_CASE_DEFAULTS if analysis == "sweep" else {})}
    unknown = sorted(set(settings) - set(allowed))
    if unknown:
        raise StudyError(f"{analysis} setting '{unknown[0]}' is not known; allowed: "
                         f"{', '.join(allowed)}")
    s = {**defaults, **settings}
    s["solver"] = dict(s.get("solver") or {}) if "solver" in defaults else None
    if s["solver"] is None:
        del s["solver"]
    if analysis == "sweep":
        for k in ("f_min", "f_max", "step", "refine_step", "superharmonic_ratio"):
            s[k] = float(s[k])
            if not (s[k] > 0 and math.isfinite(s[k])):
                raise StudyError(f"sweep setting {k} = {s[k]} must be > 0 and finite")
        if s["f_max"] <= s["f_min"]:
            raise StudyError(f"sweep band {s['f_min']:g}-{s['f_max']:g} Hz is empty")
        if s["refine_step"] > s["step"]:
            raise StudyError(f"refine_step {s['refine_step']:g} Hz must be <= step "
                             f"{s['step']:g} Hz")
        if (s["f_max"] - s["f_min"]) / s["step"] > 20_000:
            raise StudyError("sweep grid has more than 20000 points; use a coarser step")
        if s["direction"] not in ("up", "both"):
            raise StudyError(f"sweep direction '{s['direction']}': allowed up, both")
        s["max_jumps"] = int(s["max_jumps"])
        if s["max_jumps"] < 1:
            raise StudyError("max_jumps must be >= 1")
        _normalise_worst_case(s)
    elif analysis == "branch":
        s["f_min"], s["f_max"] = float(s["f_min"]), float(s["f_max"])
        if not (0 < s["f_min"] < s["f_max"] and math.isfinite(s["f_max"])):
            raise StudyError(f"branch range {s['f_min']:g}-{s['f_max']:g} Hz is empty")
        if s["continuation"] not in ("hbm", "shooting"):
            raise StudyError(f"branch continuation '{s['continuation']}': allowed hbm, "
                             f"shooting")
        s["harmonics"] = int(s["harmonics"])
        s["follow_subharmonics"] = bool(s["follow_subharmonics"])
        s["max_points"] = int(s["max_points"])
    elif analysis == "release":
        _normalise_release(s)
    elif analysis == "static":
        s["load_max"] = float(s["load_max"])
        if not (s["load_max"] > 0 and math.isfinite(s["load_max"])):
            raise StudyError(f"load_max = {s['load_max']} N must be > 0 and finite")
        s["points_per_phase"] = int(s["points_per_phase"])
    else:
        freqs = [float(f) for f in np.atleast_1d(s["freqs"])]
        if not freqs:
            raise StudyError("steady analysis: the frequency list is empty")
        if any(not (f > 0 and math.isfinite(f)) for f in freqs):
            raise StudyError(f"steady analysis: frequencies must be > 0 and finite, got "
                             f"{freqs}")
        s["freqs"] = freqs
    return s


def _normalise_release(s: dict) -> None:
    """Check the release settings in place (the model's own checks, one line each)."""
    from ..separation.settings import FIELDS as RS_FIELDS
    from ..separation.settings import ReleaseSettings
    from ..separation.srs import check_q

    try:
        ReleaseSettings(**{k: float(s[k]) for k in RS_FIELDS})
        s["Q"] = check_q(float(s["Q"]))
    except InputError as exc:
        raise StudyError(f"release setting: {exc}") from None
    for k in RS_FIELDS:
        s[k] = float(s[k])
    s["srs_min_hz"], s["srs_max_hz"] = float(s["srs_min_hz"]), float(s["srs_max_hz"])
    s["srs_points"] = int(s["srs_points"])
    if not (0 < s["srs_min_hz"] < s["srs_max_hz"] < math.inf) or s["srs_points"] < 1:
        raise StudyError(f"release SRS band {s['srs_min_hz']:g}-{s['srs_max_hz']:g} Hz, "
                         f"{s['srs_points']} points: allowed 0 < min < max, points >= 1")


def _normalise_worst_case(s: dict) -> None:
    """Check the worst-case settings in place; drop them all while the feature is off."""
    on = s.get("worst_case", False)
    if not isinstance(on, bool | np.bool_):
        raise StudyError(f"sweep setting worst_case = {on!r}: allowed true, false")
    if not on:
        given = sorted(k for k in WORST_CASE_DEFAULTS if k in s and k != "worst_case")
        if given:
            raise StudyError(f"sweep setting {given[0]} applies with worst_case = true only")
        s.pop("worst_case", None)
        return
    for k, v in WORST_CASE_DEFAULTS.items():
        s.setdefault(k, v)
    s["worst_case"] = True
    for k, lo, hi in (("worst_case_samples", 1, 100_000), ("worst_case_kmax", 1, 64)):
        v = s[k]
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or not lo <= v <= hi:
            raise StudyError(f"sweep setting {k} = {v!r}: allowed integers {lo}..{hi}")
        s[k] = int(v)
    step = s["worst_case_step"]
    if step is None:
        s["worst_case_step"] = s["step"]
    else:
        try:
            step = float(step)
        except (TypeError, ValueError):
            step = math.nan
        if not (step > 0 and math.isfinite(step)):
            raise StudyError(f"sweep setting worst_case_step = {s['worst_case_step']!r}: "
                             "must be > 0 Hz and finite")
        if (s["f_max"] - s["f_min"]) / step > 20_000:
            raise StudyError("worst-case grid has more than 20000 points; use a coarser "
                             "worst_case_step")
        s["worst_case_step"] = step


def worst_case_grid(s: dict) -> np.ndarray:
    """The frequency grid of the worst-case search of a sweep analysis (Hz)."""
    n = int(math.floor((s["f_max"] - s["f_min"]) / s["worst_case_step"] + 1e-9)) + 1
    return s["f_min"] + s["worst_case_step"] * np.arange(n)


def sweep_grid(s: dict) -> np.ndarray:
    """The coarse frequency grid of a sweep analysis (Hz)."""
    n = int(math.floor((s["f_max"] - s["f_min"]) / s["step"] + 1e-9)) + 1
    return s["f_min"] + s["step"] * np.arange(n)


# --- schema ------------------------------------------------------------------------
def feature_schema(analysis: str, s: dict) -> dict[str, dict]:
    """``{feature: {"units", "long_name", "dims": ((dim, coords, attrs), ...)}}``.

    ``dims`` are the feature's own dimensions beyond the study's (jumps,
    frequencies); the study adds its parameter dimensions in front.
    """
    def f(units, long_name, dims=()):
        return {"units": units, "long_name": long_name, "dims": dims}

    res = f"{s.get('refine_step', 0):g} Hz re-stepping + parabolic vertex"
    if analysis == "sweep":
        jdim = (("jump", np.arange(s["max_jumps"]), {"long_name": "jump index (NaN: none)"}),)
        out = {
            "resonance_hz": f("Hz", f"primary resonance frequency (largest period-1 response, "
                                    f"up sweep; {res})"),
            "resonance_amplitude_m": f("m", "payload amplitude at the primary resonance"),
            "superharmonic_hz": f("Hz", "frequency of the largest period-1 local maximum "
                                        f"below {s['superharmonic_ratio']:g} x resonance "
                                        f"(NaN: none; {res})"),
            "superharmonic_amplitude_m": f("m", "payload amplitude at the superharmonic peak"),
            "subharmonic_start_hz": f("Hz", "lower edge of the widest period-2 (1/2 "
                                            "subharmonic) range, up sweep (NaN: none)"),
            "subharmonic_end_hz": f("Hz", "upper edge of the widest period-2 range"),
            "subharmonic_peak_hz": f("Hz", f"largest response in that range ({res})"),
            "subharmonic_amplitude_m": f("m", "payload amplitude at the subharmonic peak"),
            "n_subharmonic_ranges": f("1", "number of separate period-2 ranges (up sweep)"),
            "jumps_up_hz": f("Hz", "jump frequencies of the up sweep, ascending "
                                   "(confirmed and located to 0.01 Hz by re-stepping)", jdim),
            "jumps_down_hz": f("Hz", "jump frequencies of the down sweep (NaN if not swept)",
                               jdim),
            "gap_max_m": f("m", "maximum joint gap Z_R = 2 z_r over the coarse sweep points"),
            "tension_max_N": f("N", "maximum axial joint load T(t) over the coarse sweep"),
            "slip_capacity_N": f("N", "slip capacity T_max (ERRATA closed form of Eq. 18)"),
            "slip_margin_N": f("N", "slip margin T_max - max T(t) (negative: the wedge would "
                                    "slip out)"),
            "linear_resonance_hz": f("Hz", "Eq. (24) as printed, sqrt(k_s/(2m))/(2 pi) "
                                           "(NaN with structures)"),
            "linear_resonance_paper_hz": f("Hz", "Eq. (24) with k_s, sqrt(k_s/m)/(2 pi): the "
                                                 "paper's 242 Hz convention (NaN with "
                                                 "structures)"),
            "n_not_periodic": f("1", "coarse sweep points without a periodic steady state "
                                     "(named not periodic, or a solver failure)"),
            "n_points": f("1", "steady states computed (coarse and refined)"),
            "n_failed_points": f("1", "steady states that did not converge (coarse and "
                                      "refined); every feature is read from the others"),
        }
        if s.get("worst_case"):
            how = (f"attractor search with the exact solver every {s['worst_case_step']:g} "
                   f"Hz, {s['worst_case_samples']} samples, k <= {s['worst_case_kmax']}")
            out.update({
                "worst_case_amplitude_m": f("m", "largest stable response amplitude over the "
                                                 f"band, any coexisting response ({how}); "
                                                 "NaN: none found"),
                "worst_case_hz": f("Hz", "frequency of that response (a grid frequency of "
                                         "the search)"),
                "worst_case_k": f("1", "its period multiple k (1/k subharmonic; NaN: none)"),
            })
        return out
    if analysis == "branch":
        def pdim(name):
            return ((name, np.arange(s["max_points"]), {"long_name": f"{name} index"}),)

        return {
            "resonance_hz": f("Hz", "primary resonance: largest amplitude on the period-1 "
                                    "branch (continuation, parabolic vertex of the points)"),
            "resonance_amplitude_m": f("m", "payload amplitude at that point"),
            "resonance_stable": f("1", "stability of the branch point nearest the resonance"),
            "folds_hz": f("Hz", "fold (saddle-node) frequencies, NaN padded", pdim("fold")),
            "period_doublings_hz": f("Hz", "period-doubling frequencies, NaN padded",
                                     pdim("doubling")),
            "n_branches": f("1", "branches computed"),
        }
    if analysis == "release":
        return {
            "srs_peak_interface_g": f("g", f"largest maximax SRS (Q = {s['Q']:g}) of the "
                                           "flange rings' radial acceleration"),
            "srs_peak_interface_hz": f("Hz", "its natural frequency"),
            "srs_peak_payload_g": f("g", "largest maximax SRS of the payload's interface "
                                         "axial acceleration"),
            "peak_interface_g": f("g", "peak radial acceleration of the flange rings"),
            "peak_payload_g": f("g", "peak axial acceleration of the payload's interface"),
            "stored_energy_J": f("J", "energy stored at preload in the rings, flanks, "
                                      "shells, flanges and payload"),
            "band_energy_J": f("J", "the band's strain energy at preload (freed at the cut)"),
            "kinetic_end_J": f("J", "kinetic energy at the window's end (mostly the band "
                                    "and V-segments flying out)"),
            "dissipated_J": f("J", "dissipated by damping over the window"),
            "band_work_J": f("J", "work of the band's tension on the V-segments"),
            "balance_error_J": f("J", "largest imbalance of the energy ledger"),
            "band_max_outward_m": f("m", "the band's largest outward travel in the window"),
        }
    if analysis == "static":
        return {
            "gap_max_m": f("m", "maximum relative displacement Z_R over the load cycle"),
            "gap_zero_load_m": f("m", "Z_R at zero axial load (> 0: initial gap, < 0: the "
                                      "preload closes the joint)"),
            "compliance_open_m_per_N": f("m/N", "dZ_R/dT of the open branch"),
            "compliance_closed_m_per_N": f("m/N", "dZ_R/dT of the closed branch"),
            "slip_capacity_N": f("N", "slip capacity T_max"),
            "slip_margin_N": f("N", "T_max - load_max"),
        }
    fdim = (("frequency", np.asarray(s["freqs"]), {"units": "Hz",
                                                   "long_name": "excitation frequency"}),)
    return {
        "amplitude_m": f("m", "payload amplitude (half peak-to-peak of z), steady state "
                              "from rest", fdim),
        "mean_m": f("m", "payload balance position (mean of z)", fdim),
        "period_multiple": f("1", "response period in excitation periods (NaN: not "
                                  "converged)", fdim),
        "gap_max_m": f("m", "maximum joint gap Z_R = 2 z_r", fdim),
        "tension_max_N": f("N", "maximum axial joint load T(t)", fdim),
        "slip_capacity_N": f("N", "slip capacity T_max"),
        "slip_margin_N": f("N", "T_max - max T(t)", fdim),
        "n_points": f("1", "steady states computed"),
        "n_failed_points": f("1", "steady states that did not converge (their values NaN)"),
    }


def nan_features(analysis: str, s: dict) -> dict:
    """All features NaN (a case whose analysis failed), shaped as the schema says."""
    out = {}
    for name, meta in feature_schema(analysis, s).items():
        shape = tuple(len(d[1]) for d in meta["dims"])
        out[name] = np.full(shape, np.nan).tolist() if shape else float("nan")
    return out


# --- helpers -----------------------------------------------------------------------
def _tension_max(ss, p: JointParameters, k_s: float, Z_H: float) -> float:
    """Largest ``T(t) = 2 pi Rbar ((k_s/2)(z - u) - k_s z_r)`` of a steady state (N).

    ``u`` is ``z_H``, or the adapter's interface: the fifth column of a coupled system's
    view (:func:`_coupled_view`). NaN for a point that did not converge (its trajectory
    is no steady state).
    """
    if not ss.ok or len(ss.x) == 0 or not np.all(np.isfinite(ss.x)):
        return float("nan")
    zh = Z_H * np.sin(2.0 * math.pi * ss.frequency_hz * np.asarray(ss.t))
    u = ss.x[:, 4] if ss.x.shape[1] > 4 else zh
    pt = 0.5 * k_s * (ss.x[:, 0] - u) - k_s * ss.x[:, 1]
    return float(dynamic_circumference(p) * pt.max())


def _good(x0) -> bool:
    return x0 is not None and len(x0) > 0 and bool(np.all(np.isfinite(x0)))


class _Context:
    """What the refinement steps share: the solver, the step, and a point/failure count.

    Its :meth:`solve` is the solver's, counted, so that it can stand for the
    solver in :func:`~clampband.analysis.stepping.stepped_sine` and the jump
    confirmation. ``view`` maps a coupled system's steady state to the paper's
    layout (:func:`_coupled_view`); ``state_size`` is the length of a carried state.
    """

    def __init__(self, solver, refine_step, view=None, state_size=4):
        self.solver, self.h = solver, refine_step
        self.view, self.state_size = view, state_size
        self.points = 0
        self.failed = 0

    def solve(self, frequency_hz, x0=None):
        ss = self.solver.solve(frequency_hz, x0)
        self.points += 1
        self.failed += 1 if ss.status.failed else 0
        return ss if self.view is None else self.view(ss)


def _coupled_view(cm):
    """A steady state of the coupled system ``cm`` seen in the paper's layout.

    Its ``x`` becomes ``(z, z_r, z', z_r')`` of the payload's interface and the flange
    (what :func:`~clampband.analysis.harmonics.summarise` reads), with the adapter's
    interface ``u`` as a fifth column when there is one; ``x0`` stays the full state
    (the one a stepped sine carries on).
    """
    from dataclasses import replace

    names = cm.system.dof_names
    n = len(names)
    iz, ir = cm.interface, names.index("z_r")
    iu = next((j for j, nm in enumerate(names) if nm.startswith("adapter.")), None)
    cols = [iz, ir, n + iz, n + ir] + ([iu] if iu is not None else [])

    def view(ss):
        x = np.asarray(ss.x, float)
        if x.ndim != 2 or x.shape[1] != 2 * n:
            return ss  # no trajectory kept (a failed point): nothing to map
        return replace(ss, x=x[:, cols])

    return view


def _solver_of(p: JointParameters, method: str, options: dict, structures, excitation):
    """``(solver, view, state_size)`` for Eq. (22) of ``p`` or, with ``structures``
    (``{"payload": ..., "adapter": ...}``), the coupled system, under ``excitation``."""
    if not structures:
        return (get_solver(method)(DynamicSystem.from_params(p, excitation=excitation),
                                   **options), None, 4)
    from ..structures.coupling import coupled_system

    cm = coupled_system(p, structures.get("payload"), structures.get("adapter"))
    cls = get_solver(method)
    if not cls.takes_assemblies:
        raise StudyError(f"method '{method}' does not take structures (--payload/--adapter)")
    return cls(cm.system, excitation, **options), _coupled_view(cm), 2 * cm.system.n_dofs


def _step(ctx: _Context, freqs, x0):
    """Stepped sine over ``freqs`` from state ``x0``: summaries (failed ones are NaN)."""
    x0 = x0 if _good(x0) else None
    return [summarise(ss) for ss in stepped_sine(ctx, freqs, x0)]


def _coarse_sweep(ctx: _Context, direction, freqs) -> SweepResult:
    """A stepped-sine sweep as :func:`~clampband.analysis.frf.frequency_sweep` does it
    (each steady state starts from the previous one), keeping every state."""
    pts, states = [], []
    carried = np.full((len(freqs), ctx.state_size), np.nan)
    for n, ss in enumerate(stepped_sine(ctx, freqs)):
        pts.append(summarise(ss))
        states.append(ss)
        x0 = carried_state(ss)
        if x0 is not None:
            carried[n] = x0
    return SweepResult(direction, np.asarray(freqs, float), pts, 0.0, states, carried)


def _fine(fa: float, fb: float, h: float) -> np.ndarray:
    """Points from ``fa`` (excluded) to ``fb`` (included) every about ``h`` (either order)."""
    n = max(1, int(round(abs(fb - fa) / h)))
    return fa + (fb - fa) * np.arange(1, n + 1) / n


def _vertex(f, a, i):
    """Vertex of the parabola through points i-1, i, i+1 (or the point itself at an end)."""
    if i <= 0 or i >= len(a) - 1 or not np.all(np.isfinite(a[i - 1:i + 2])):
        return float(f[i]), float(a[i])
    x1, x2, x3 = f[i - 1], f[i], f[i + 1]
    y1, y2, y3 = a[i - 1], a[i], a[i + 1]
    den = (x1 - x2) * (x1 - x3) * (x2 - x3)
    A = (x3 * (y2 - y1) + x2 * (y1 - y3) + x1 * (y3 - y2)) / den
    B = (x3**2 * (y1 - y2) + x2**2 * (y3 - y1) + x1**2 * (y2 - y3)) / den
    C = (x2 * x3 * (x2 - x3) * y1 + x3 * x1 * (x3 - x1) * y2 + x1 * x2 * (x1 - x2) * y3) / den
    if A >= 0:
        return float(x2), float(y2)
    xv = -B / (2 * A)
    xv = min(max(xv, x1), x3)
    return float(xv), float(A * xv**2 + B * xv + C)


def _refine_peak(ctx, f, states, i, k_required):
    """Re-step from the coarse point before ``i`` to the one after; parabolic vertex."""
    lo = max(i - 1, 0)
    hi = min(i + 1, len(f) - 1)
    x0 = states[lo - 1].x0 if lo > 0 else None
    fine_f = np.concatenate([[f[lo]], _fine(f[lo], f[hi], ctx.h)])
    pts = _step(ctx, fine_f, x0)
    a = np.array([p.amplitude if p.period_multiple == k_required else np.nan for p in pts])
    if not np.any(np.isfinite(a)):  # the refined points lost the period: keep the coarse one
        return float(f[i]), float(summarise(states[i]).amplitude)
    j = int(np.nanargmax(a))
    return _vertex(fine_f, a, j)


def _runs(mask):
    """Index runs ``(i0, i1)`` (inclusive) where ``mask`` is true."""
    runs, start = [], None
    for i, m in enumerate(mask):
        if m and start is None:
            start = i
        if start is not None and (not m or i == len(mask) - 1):
            runs.append((start, i if m else i - 1))
            start = None
    return runs


def _refine_edge(ctx, f_from, f_to, x_from, from_inside, k_inside):
    """Where the period stops (or starts) being ``k_inside`` between two coarse points.

    ``from_inside`` says whether the coarse point ``f_from`` (whose state is
    ``x_from``) has period ``k_inside``; the edge is the midpoint of the first
    refined step across which that changes.
    """
    fine_f = _fine(f_from, f_to, ctx.h)
    pts = _step(ctx, fine_f, x_from)
    prev_f = f_from
    for ff, pt in zip(fine_f, pts):
        if not pt.converged:
            continue  # no period known there: the edge lies beyond
        if (pt.period_multiple == k_inside) != from_inside:
            return float(0.5 * (prev_f + ff))
        prev_f = ff
    return float(0.5 * (f_from + f_to))


def _refine_jumps(ctx: _Context, sweep, max_jumps):
    """Jumps of one sweep direction, each confirmed and located by re-stepping
    (:func:`~clampband.analysis.frf.confirm_jump`, to 0.01 Hz).

    Read from converged points only: a candidate's interval runs between the two
    converged sweep points around it, whatever failed points lie between; a steep
    but continuous change (a supercritical period doubling) is not a jump.
    """
    out = sweep_jumps(sweep, ctx)[:max_jumps]
    return out + [float("nan")] * (max_jumps - len(out))


# --- analyses ----------------------------------------------------------------------
def sweep_features(p: JointParameters, method: str, s: dict, structures=None,
                   excitation=None) -> dict:
    """Features of a coarse sweep with local refinement (see the module docstring);
    ``structures``: ``{"payload": ..., "adapter": ...}`` on the joint, or None;
    ``excitation``: the base's (default the paper's 1 mm)."""
    excitation = harmonic(excitation)
    s = normalise_settings("sweep", s)
    if structures and s.get("worst_case"):
        raise StudyError("sweep setting worst_case searches the paper's model only; not with "
                         "structures (--payload/--adapter)")
    c = derive(p)
    freqs = sweep_grid(s)
    solver, view, size = _solver_of(p, method, dict(s["solver"]), structures, excitation)
    ctx = _Context(solver, s["refine_step"], view, size)
    up = _coarse_sweep(ctx, "up", freqs)
    down = _coarse_sweep(ctx, "down", freqs[::-1]) if s["direction"] == "both" else None
    # features from the converged points of the up sweep (ascending) only
    conv = up.converged
    f = np.asarray(up.frequency_hz)[conv]
    a = up.array("amplitude")[conv]
    k = up.array("period_multiple")[conv]
    st = [ss for ss, c in zip(up.steady_states, conv) if c]
    nan = float("nan")
    out = dict.fromkeys(feature_schema("sweep", s), nan)

    ok1 = (k == 1) & np.isfinite(a)
    if np.any(ok1):
        i = int(np.argmax(np.where(ok1, a, -np.inf)))
        out["resonance_hz"], out["resonance_amplitude_m"] = _refine_peak(ctx, f, st, i, 1)
        limit = s["superharmonic_ratio"] * out["resonance_hz"]
        cands = [j for j in range(1, len(f) - 1)
                 if f[j] < limit and ok1[j] and ok1[j - 1] and ok1[j + 1]
                 and a[j] >= a[j - 1] and a[j] > a[j + 1]]
        if cands:
            j = max(cands, key=lambda j: a[j])
            out["superharmonic_hz"], out["superharmonic_amplitude_m"] = _refine_peak(
                ctx, f, st, j, 1)

    runs = _runs(k == 2)
    out["n_subharmonic_ranges"] = float(len(runs))
    if runs:
        i0, i1 = max(runs, key=lambda r: (f[r[1]] - f[r[0]], -r[0]))
        out["subharmonic_start_hz"] = (
            _refine_edge(ctx, f[i0 - 1], f[i0], st[i0 - 1].x0, False, 2) if i0 > 0
            else float(f[i0]))
        out["subharmonic_end_hz"] = (
            _refine_edge(ctx, f[i1], f[i1 + 1], st[i1].x0, True, 2) if i1 < len(f) - 1
            else float(f[i1]))
        j = i0 + int(np.nanargmax(a[i0:i1 + 1]))
        out["subharmonic_peak_hz"], out["subharmonic_amplitude_m"] = _refine_peak(
            ctx, f, st, j, 2)

    out["jumps_up_hz"] = _refine_jumps(ctx, up, s["max_jumps"])
    out["jumps_down_hz"] = (_refine_jumps(ctx, down, s["max_jumps"]) if down is not None
                            else [nan] * s["max_jumps"])
    sweeps = [sw for sw in (up, down) if sw is not None]
    zr = np.concatenate([sw.array("zr_max") for sw in sweeps])
    out["gap_max_m"] = float(2.0 * np.nanmax(zr)) if np.any(np.isfinite(zr)) else nan
    tens = [_tension_max(ss, p, c.k_s, excitation.amplitude_m) for sw in sweeps
            for ss in sw.steady_states]
    tmax = float(np.nanmax(tens)) if np.any(np.isfinite(tens)) else nan
    out["tension_max_N"] = tmax
    out["slip_capacity_N"] = c.slip_capacity_N
    out["slip_margin_N"] = c.slip_capacity_N - tmax
    if not structures:  # Eq. (24) is the rigid payload's: NaN with structures
        out["linear_resonance_hz"] = linear_resonance_hz(p, 0.5)
        out["linear_resonance_paper_hz"] = linear_resonance_hz(p, 1.0)
    out["n_not_periodic"] = float(sum(not pt.converged for sw in sweeps for pt in sw.points))
    out["n_points"] = float(ctx.points)
    out["n_failed_points"] = float(ctx.failed)
    if s.get("worst_case"):
        from ..attractors.worst_case import worst_case_response

        wc = worst_case_response(p, worst_case_grid(s), s["worst_case_samples"],
                                 s["worst_case_kmax"], 0, excitation=excitation)
        amp, f_wc, k_wc = wc.worst()
        out["worst_case_amplitude_m"], out["worst_case_hz"] = amp, f_wc
        out["worst_case_k"] = float(k_wc) if k_wc else nan
    return {k: (float(v) if not isinstance(v, list) else [float(x) for x in v])
            for k, v in out.items()}


def static_features(p: JointParameters, method: str, s: dict, structures=None,
                    excitation=None) -> dict:
    """Features of the Eq. (23) load cycle to ``load_max`` (``method`` and ``excitation``
    are not used)."""
    from ..static import load_cycle

    if structures:
        raise StudyError(STATIC_WITH_STRUCTURES)
    s = normalise_settings("static", s)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = load_cycle(p, s["load_max"], points_per_phase=s["points_per_phase"])
    sl = r.slopes()
    return {
        "gap_max_m": float(np.max(r.Z_R)),
        "gap_zero_load_m": float(r.Z_R_at_zero_load),
        "compliance_open_m_per_N": float(sl["open"]),
        "compliance_closed_m_per_N": float(sl["closed"]),
        "slip_capacity_N": float(r.slip_capacity_N),
        "slip_margin_N": float(r.slip_capacity_N - s["load_max"]),
    }


def steady_features(p: JointParameters, method: str, s: dict, structures=None,
                    excitation=None) -> dict:
    """Steady states from rest at each frequency of ``s["freqs"]`` (Fig. 16)."""
    s = normalise_settings("steady", s)
    excitation = harmonic(excitation)
    c = derive(p)
    solver, view, _ = _solver_of(p, method, dict(s["solver"]), structures, excitation)
    if view is not None:
        solver = _Context(solver, 0.0, view)
    cols = {k: [] for k in ("amplitude_m", "mean_m", "period_multiple", "gap_max_m",
                            "tension_max_N", "slip_margin_N")}
    failed = 0
    for f in s["freqs"]:
        ss = solver.solve(float(f))
        sm = summarise(ss)
        ok = sm.converged
        failed += 0 if ok else 1
        t = _tension_max(ss, p, c.k_s, excitation.amplitude_m)
        cols["amplitude_m"].append(sm.amplitude if ok else float("nan"))
        cols["mean_m"].append(sm.mean if ok else float("nan"))
        cols["period_multiple"].append(float(sm.period_multiple) if ok else float("nan"))
        cols["gap_max_m"].append(2.0 * sm.zr_max if ok else float("nan"))
        cols["tension_max_N"].append(t)
        cols["slip_margin_N"].append(c.slip_capacity_N - t)
    out = {k: [float(x) for x in v] for k, v in cols.items()}
    out["slip_capacity_N"] = float(c.slip_capacity_N)
    out["n_points"] = float(len(s["freqs"]))
    out["n_failed_points"] = float(failed)
    return out


def branch_features(p: JointParameters, method: str, s: dict, structures=None,
                    excitation=None) -> dict:
    """Primary resonance and bifurcations from continuation (``analysis.branches``).

    ``method`` (the steady-state solver) is not used: the branch is continued by
    ``s["continuation"]`` (``hbm`` or ``shooting`` on the exact return map). With
    ``structures``: harmonic balance on the coupled system, its linear DOFs condensed,
    Hill's stability on a reduction to the joint and :data:`BRANCH_HILL_MODES` modes
    (as ``clampband branch --payload``).
    """
    try:
        from ..analysis.branches import frequency_response_branches
    except ImportError as exc:
        raise StudyError(f"the branch analysis is not available: {exc}") from None
    s = normalise_settings("branch", s)
    if not structures:
        bs = frequency_response_branches(p, s["f_min"], s["f_max"], method=s["continuation"],
                                         harmonics=s["harmonics"] or None,
                                         follow_subharmonics=s["follow_subharmonics"],
                                         excitation=excitation)
    else:
        from ..analysis.coupled import coupled_branches

        bs = coupled_branches(p, s["f_min"], s["f_max"], s["continuation"],
                              s["harmonics"] or None, s["follow_subharmonics"],
                              structures.get("payload"), structures.get("adapter"),
                              BRANCH_HILL_MODES, excitation=excitation)
    nan = float("nan")
    out = {"resonance_hz": nan, "resonance_amplitude_m": nan, "resonance_stable": nan}
    best = None
    for b in bs.branches:
        if b.period_multiple != 1 or len(b.amplitude) == 0:
            continue
        i = int(np.nanargmax(b.amplitude))
        if best is None or b.amplitude[i] > best[0].amplitude[best[1]]:
            best = (b, i)
    if best is not None:
        b, i = best
        out["resonance_hz"], out["resonance_amplitude_m"] = _vertex(
            np.asarray(b.value, float), np.asarray(b.amplitude, float), i)
        out["resonance_stable"] = float(bool(b.stable[i]))

    def pad(v):
        v = sorted(float(x) for x in v)[:s["max_points"]]
        return v + [nan] * (s["max_points"] - len(v))

    out["folds_hz"] = pad(bs.folds_hz)
    out["period_doublings_hz"] = pad(bs.period_doublings_hz)
    out["n_branches"] = float(len(bs.branches))
    return {k: (float(v) if not isinstance(v, list) else v) for k, v in out.items()}


def release_features(p: JointParameters, method: str, s: dict, structures,
                     excitation=None) -> dict:
    """The separation shock of one case (:func:`clampband.separation.run.release`): SRS
    peaks, accelerations, the energy ledger. ``method`` and ``excitation`` are not used
    (the release has its own integrator, and no base motion)."""
    from ..separation.run import release
    from ..separation.settings import FIELDS as RS_FIELDS
    from ..separation.settings import ReleaseSettings
    from ..sine.spec import G0_M_S2 as g

    st = ReleaseSettings(**{k: s[k] for k in RS_FIELDS})
    structures = structures or {}
    r = release(p, settings=st, payload=structures.get("payload"),
                adapter=structures.get("adapter"), Q=s["Q"],
                freqs=np.geomspace(s["srs_min_hz"], s["srs_max_hz"], s["srs_points"]))
    ring, pay = r.outputs[-1], r.outputs[0]
    k = int(np.argmax(r.srs[ring]["maximax"]))
    return {"srs_peak_interface_g": float(r.srs[ring]["maximax"][k] / g),
            "srs_peak_interface_hz": float(r.srs_frequency_hz[k]),
            "srs_peak_payload_g": float(r.srs[pay]["maximax"].max() / g),
            "peak_interface_g": r.peak_g[ring], "peak_payload_g": r.peak_g[pay],
            "stored_energy_J": r.stored_energy, "band_energy_J": r.band_energy,
            "kinetic_end_J": float(r.kinetic[-1]), "dissipated_J": float(r.dissipated[-1]),
            "band_work_J": float(r.band_work[-1]),
            "balance_error_J": float(np.abs(r.balance_error()).max()),
            "band_max_outward_m": r.band_envelope["max_outward_m"]}


ANALYSIS_FUNCTIONS = {"sweep": sweep_features, "static": static_features,
                      "steady": steady_features, "branch": branch_features,
                      "release": release_features}


def evaluate(p: JointParameters, analysis: str, method: str, settings: dict,
             structures=None, excitation=None) -> dict:
    """Run ``analysis`` on ``p`` and return its features (see :func:`feature_schema`);
    ``structures``: ``{"payload": ..., "adapter": ...}`` on the joint (beyond the paper);
    ``excitation``: the base's (a HarmonicBase or an amplitude in m; default the paper's)."""
    return ANALYSIS_FUNCTIONS[analysis](p, method, settings, structures or None,
                                        excitation=excitation)
