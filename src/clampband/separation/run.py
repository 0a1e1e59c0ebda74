"""``release``: the separation shock of one release, from preload to the shock spectrum."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, SolverError
from ..parameters import check_joint_parameters
from .model import ReleaseModel
from .profile import ReleaseProfile
from .result import ReleaseResult
from .settings import ReleaseSettings
from .srs import SRSSpec, check_q, default_frequencies, srs

#: bytes of the histories per step and DOF (displacement, velocity, acceleration)
_BYTES_PER_STEP_DOF = 3 * 8


def release(params, **kwargs) -> ReleaseResult:
    """Release the band of a preloaded joint and compute the shock it sends out: checks
    every argument (:func:`prepare`), then runs (:meth:`ReleaseJob.run`).

    Examples
    --------
    >>> from clampband import JointParameters
    >>> r = release(JointParameters(), settings=ReleaseSettings(duration=0.005))  # doctest: +SKIP
    >>> round(r.stored_energy, 2)                                         # doctest: +SKIP
    8.81
    """
    return prepare(params, **kwargs).run()


@dataclass(frozen=True, eq=False)
class ReleaseJob:
    """A checked release, ready to run (what :func:`prepare` returns)."""

    params: object
    settings: ReleaseSettings
    profile: ReleaseProfile
    model: ReleaseModel
    rows: dict
    outputs: tuple[str, ...]
    steps: int
    frequencies: np.ndarray
    Q: float
    spec: object

    def run(self) -> ReleaseResult:
        """Integrate from preload over the window; the SRS of every output."""
        from ._kernel import integrate, stored_energy

        model, s, prof, rows = self.model, self.settings, self.profile, self.rows
        nsteps = self.steps
        q0 = model.preloaded_state()
        v0 = np.zeros_like(q0)
        Minv = np.linalg.inv(model.M)
        Q_, Vel, A, FH, ledger, status = integrate(
            model.M, Minv, model.K, model.C, model.elements, model.element_params,
            model.global_params, prof.time_s, prof.fraction, q0, v0, nsteps, 50)
        if status:
            raise SolverError(f"release: the implicit step did not converge at t = "
                              f"{status * s.time_step * 1e3:.4g} ms (step {status}); try a "
                              "finer time_step")
        if not (np.all(np.isfinite(Q_)) and np.all(np.isfinite(A))):
            raise SolverError("release: the solution is not finite (diverged)")
        kin, strain = stored_energy(Q_, Vel, model.M, model.K, model.elements,
                                    model.element_params, model.global_params)
        scale = model.circumference / model.weight
        t = np.arange(nsteps + 1) * s.time_step
        names = self.outputs
        disp = {nm: Q_ @ rows[nm] for nm in names}
        acc = {nm: A @ rows[nm] for nm in names}
        spectra = {nm: srs(acc[nm], 1.0 / s.time_step, self.frequencies, self.Q)
                   for nm in names}
        E = model.elements
        return ReleaseResult(
            params=self.params, settings=s, profile=prof, model=model, time_s=t,
            outputs=names, displacement=disp, acceleration=acc, flank_force=FH,
            ring_radial=Q_[:, E[:, 1]], band_radial=Q_[:, E[:, 2]],
            flange_opening=Q_[:, E[:, 0]], kinetic=kin * scale, strain=strain * scale,
            dissipated=ledger[:, 0] * scale, wedge_work=ledger[:, 1] * scale,
            band_work=ledger[:, 2] * scale, stored=model.stored_by_part(q0),
            Q=self.Q, srs_frequency_hz=self.frequencies, srs=spectra, spec=self.spec)


def prepare(params, *, release_time: float | None = None,
            profile: ReleaseProfile | str | None = None,
            settings: ReleaseSettings | None = None, payload=None, adapter=None,
            outputs=None, Q: float = 10.0, freqs=None, spec: SRSSpec | str | None = None,
            sectors: int = 1, bolts: int = 1, front_speed: float | None = None
            ) -> ReleaseJob:
    """Check every argument of a release and build its model (nothing integrated yet).

    Parameters
    ----------
    params : the joint (JointParameters); ``S`` its preload
    release_time : ``t_r`` (s) of a ramp from ``S`` to 0 (default the settings', 1 ms)
    profile : a :class:`ReleaseProfile` or the path of a CSV (``time_s,fraction``), in
        place of the ramp
    settings : the band, V-segments, flank contact and window (:class:`ReleaseSettings`)
    payload, adapter : structures on the joint (as :func:`clampband.coupled_sweep`)
    outputs : DOF names to report (default the payload's interface, the top of a payload
        structure and the rings' radial motion ``r_ring``)
    Q : the SRS's amplification, > 0.5 (default 10)
    freqs : SRS frequencies (Hz; default 200 from 100 Hz to 10 kHz)
    spec : an SRS specification (:class:`SRSSpec` or a TOML path) for the margin
    sectors, bolts, front_speed : the joint in ``sectors`` circumferential sectors, the
        tension falling at each when a front from the nearest of ``bolts`` reaches it
        (``front_speed`` m/s along the band; default the band's bar speed), see
        :class:`~clampband.separation.model.ReleaseModel`

    Returns
    -------
    ReleaseJob (its ``run()`` gives the :class:`ReleaseResult`)
    """
    from ..resources import check_memory

    p = check_joint_parameters("params", params)  # a preset name: clampband.release
    s = settings or ReleaseSettings()
    if not isinstance(s, ReleaseSettings):
        raise InputError(f"settings = {s!r}: expected ReleaseSettings")
    if release_time is not None and profile is not None:
        raise InputError("release_time and profile: give one (a ramp over release_time, or "
                         "the profile's own times)")
    if release_time is not None:
        s = s.replace(release_time=release_time)
    if profile is None:
        prof = ReleaseProfile.ramp(s.release_time)
    elif isinstance(profile, ReleaseProfile):
        prof = profile
    else:
        prof = ReleaseProfile.from_csv(profile)
    Q = check_q(Q)
    if isinstance(spec, str):
        spec = SRSSpec.from_toml(spec)
    model = ReleaseModel.build(p, s, payload, adapter, sectors, bolts, front_speed)
    rows = model.output_rows()
    names = tuple(outputs) if outputs else model.default_outputs()
    for nm in names:
        if nm not in rows:
            raise InputError(f"output {nm!r} is not a DOF of the model; allowed: "
                             f"{', '.join(list(rows)[:12])}" + (" ..." if len(rows) > 12
                                                                 else ""))
    nsteps = int(math.ceil(s.duration / s.time_step - 1e-9))
    check_memory(f"a release of {nsteps} steps on {model.n_dofs} DOFs",
                 _BYTES_PER_STEP_DOF * (nsteps + 1) * model.n_dofs * 1.5,
                 "a shorter duration or a coarser time_step")
    sample_rate = 1.0 / s.time_step
    f = default_frequencies() if freqs is None else np.asarray(freqs, float)
    from .srs import check_frequencies

    f = check_frequencies(f, sample_rate)
    return ReleaseJob(params=p, settings=s, profile=prof, model=model, rows=rows,
                      outputs=names, steps=nsteps, frequencies=f, Q=Q, spec=spec)
