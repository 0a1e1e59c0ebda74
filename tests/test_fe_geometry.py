"""Every joint geometry that parameter validation accepts meshes, or is refused in one line.

Meshing only (gmsh, no CalculiX): the edge cases -- the shell's inner
or outer surface flush with the flange (``R3 = R0 - t_s/2``, ``R2 = R0 + t_s/2``),
``R2`` just inside ``Rf0``, a flange near its thinnest accepted ``t0``, large
wedge angles, a tall flange and the specimen preset -- and a random sample of
accepted parameter sets.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from clampband import JointParameters
from clampband.fe.geometry import FEGeometry, build_section, flange_face_z
from clampband.parameters import ParameterError
from clampband.presets import get as preset

gmsh = pytest.importorskip("gmsh", reason="gmsh (extra 'fe') not installed")
from clampband.fe.mesh import mesh_section  # noqa: E402

P = JointParameters()
R_IN, R_OUT = P.R0 - P.t_s / 2, P.R0 + P.t_s / 2
TAPER = 2 * math.tan(math.radians(P.alpha) / 2)  # the paper's taper, validate() uses it
NAMED = {"ring_joint_face", "ring_wedge_face", "ring_shell_end", "vseg_flank",
         "vseg_symmetry", "vseg_back", "belt_inner", "belt_symmetry", "block_face"}

EDGE_CASES = {
    # the inner surfaces flush: R2 = 0.600, R3 = 0.590 (= R0 - t_s/2), t0 = 0.020
    "R3-flush": dict(R2=0.600, R3=0.590, t0=0.020),
    "R2-flush": dict(R2=R_OUT),
    "both-flush": dict(R2=R_OUT, R3=R_IN),
    "R3-near-flush": dict(R3=R_IN - 2e-5),
    "R2-near-Rf0": dict(R2=P.Rf0 - 1e-5),
    "thin-flange": dict(t0=(P.R1 - P.R2) * TAPER * 1.0005),
    "thin-flange-both-flush": dict(t0=(P.R1 - R_OUT) * TAPER * 1.0005, R2=R_OUT, R3=R_IN),
    "alpha-45": dict(alpha=45.0),
    "alpha-60": dict(alpha=60.0),
    "alpha-80-thick": dict(alpha=80.0, t0=0.05),
    "tall-flange": dict(t0=0.06),
}


def _area(xy) -> float:
    x, y = np.asarray(xy).T
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def check_mesh(p: JointParameters, size: float, grading: float = 1.0):
    """Mesh ``p``'s section and check the named boundaries, orientation and sizes."""
    s = build_section(p)
    m = mesh_section(s, size, grading=grading)
    assert set(m.faces) == NAMED and all(m.faces[name] for name in NAMED)
    for body, elems in m.elements.items():
        assert elems, body
        areas = [_area([m.nodes[n] for n in conn[:4 if typ == "CAX8" else 3]])
                 for _e, typ, conn in elems]
        assert min(areas) > 0, body  # counter-clockwise, not degenerate
    # sane element count: at least a few per body, not an explosion of tiny elements
    assert 40 <= m.n_elements <= 6000, m.n_elements
    r_tip = s.tip[0]
    on = {name: np.array([m.nodes[n] for n in m.edge_nodes[name]]) for name in NAMED}
    # joint face: z = 0 from R3 to the flange tip; the block covers it
    np.testing.assert_allclose(on["ring_joint_face"][:, 1], 0.0, atol=1e-12)
    assert on["ring_joint_face"][:, 0].min() == pytest.approx(p.R3)
    assert on["ring_joint_face"][:, 0].max() == pytest.approx(r_tip)
    assert on["block_face"][:, 0].min() < p.R3 and on["block_face"][:, 0].max() > r_tip
    # wedge face and V-segment flank on the line of slope tan(alpha) through (R2, t0)
    for name in ("ring_wedge_face", "vseg_flank"):
        r, z = on[name].T
        np.testing.assert_allclose(z, [flange_face_z(x, p) for x in r], atol=1e-9)
    assert on["ring_wedge_face"][:, 0].max() == pytest.approx(r_tip)
    assert on["vseg_flank"][:, 0].min() == pytest.approx(p.Rf0)
    assert np.all(on["vseg_flank"][:, 1] > 0)  # above the joint plane
    # the loaded shell end spans the wall; z_r is read at a node exactly at (R0, t0)
    assert on["ring_shell_end"][:, 0].min() == pytest.approx(p.R0 - p.t_s / 2)
    assert on["ring_shell_end"][:, 0].max() == pytest.approx(p.R0 + p.t_s / 2)
    assert m.nodes[m.nearest_node("ring", s.junction)] == pytest.approx((p.R0, p.t0), abs=1e-12)
    return s, m


@pytest.mark.parametrize("name", list(EDGE_CASES))
def test_edge_case_geometry_meshes(name):
    check_mesh(P.replace(**EDGE_CASES[name]), 3e-3)


@pytest.mark.parametrize("name", ["R3-flush", "both-flush", "thin-flange"])
def test_edge_case_meshes_with_the_default_graded_mesh(name):
    from clampband.fe.identify import DEFAULT_GRADING, DEFAULT_MESH_SIZE

    check_mesh(P.replace(**EDGE_CASES[name]), DEFAULT_MESH_SIZE, DEFAULT_GRADING)


@pytest.mark.parametrize("name", ["specimen", "specimen-0.7"])
def test_specimen_preset_meshes(name):
    p = preset(name)
    s, m = check_mesh(p, 1.5e-3)
    assert s.tip[0] == pytest.approx(p.R1)  # no tip cut-off on the scale model


def test_thin_flange_tip_cut_off_not_a_knife_edge():
    # the FE face (slope tan(alpha)) is steeper than the paper's taper 2 tan(alpha/2):
    # at t0 just above validate()'s bound it would cross z = 0 before R1
    p = P.replace(**EDGE_CASES["thin-flange"])
    assert flange_face_z(p.R1, p) < 0
    s = build_section(p)
    r_tip, z_tip = s.tip
    assert p.Rf0 < r_tip < p.R1
    assert z_tip == pytest.approx(FEGeometry().min_tip_height_ratio * p.t0)
    # the baseline keeps its tip at R1
    assert build_section(P).tip[0] == P.R1


def test_tall_flange_gets_a_taller_v_segment():
    s = build_section(P.replace(t0=0.06))
    assert max(z for _r, z in s.bodies["vseg"]) == pytest.approx(0.068)
    assert max(z for _r, z in build_section(P).bodies["vseg"]) == pytest.approx(0.028)


@pytest.mark.parametrize("changes, parameter", [
    # accepted by validate(), but the FE's steeper face leaves no flange at the wedge head
    (dict(alpha=80.0, t0=0.013), "parameter t0"),
    # no room for the V-segment back between the groove bottom and the belt
    (dict(Rb=P.R1 + 0.003), "parameter Rb"),
])
def test_fe_refuses_with_one_line_naming_the_parameter(changes, parameter):
    p = P.replace(**changes)  # validate() accepts it
    with pytest.raises(ParameterError, match=parameter) as info:
        build_section(p)
    msg = str(info.value)
    assert "\n" not in msg and ("allowed" in msg or "needs" in msg)


def test_cli_refuses_fe_geometry_with_exit_2_before_running(capsys):
    from clampband.cli import main

    code = main(["fe", "identify", "--quiet", "--set", "alpha=80", "--set", "t0=0.013"])
    assert code == 2
    err = capsys.readouterr().err
    assert "t0" in err and "Traceback" not in err


def _accepted(draw_values) -> JointParameters | None:
    try:
        return P.replace(**draw_values)
    except ParameterError:
        return None


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(R3=st.floats(R_IN - 0.02, R_IN), R2=st.floats(R_OUT, P.Rf0 - 1e-6),
       t0=st.floats(0.001, 0.06), alpha=st.floats(8.0, 75.0), t_s=st.floats(0.002, 0.012),
       flush=st.sampled_from(["none", "R3", "R2", "both"]))
def test_any_accepted_geometry_meshes_or_is_refused_in_one_line(R3, R2, t0, alpha, t_s, flush):
    r_in, r_out = P.R0 - t_s / 2, P.R0 + t_s / 2
    if flush in ("R3", "both"):
        R3 = r_in
    if flush in ("R2", "both"):
        R2 = r_out
    p = _accepted(dict(R3=R3, R2=R2, t0=t0, alpha=alpha, t_s=t_s))
    if p is None:
        return  # validate() refuses it: nothing to mesh
    try:
        build_section(p)
    except ParameterError as exc:
        assert "\n" not in str(exc) and "parameter" in str(exc)
        return
    check_mesh(p, 3e-3)
