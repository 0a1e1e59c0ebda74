"""clampband.testdata: measured sine-test FRFs from UFF 58, CSV and NetCDF files, and back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from clampband.errors import InputError
from clampband.testdata import (
    DataArgument,
    MeasuredFRF,
    group_by_level,
    parse_data_argument,
    read_csv,
    read_data,
    read_netcdf,
    read_uff,
    select,
    write_csv,
    write_netcdf,
    write_uff,
)
from clampband.testdata import measured as M
from clampband.testdata.uff import _pyuff, _set_transmissibility

# 15 points (odd: pyuff's real uneven writer had a bug there) with <= 6 significant
# digits: the E13.5 abscissa of UFF 58 keeps them exactly
FREQ = np.round(np.geomspace(5.0, 400.0, 15), 3)
LEVEL = 0.1 + 0.2  # 0.30000000000000004: the level is written to its last bit
DISP = LEVEL / 100  # 0.0030000000000000005 m: the displacement too


def _h(f, fn=120.0, zeta=0.05):
    r = f / fn
    return (1 + 2j * zeta * r) / (1 - r**2 + 2j * zeta * r)


def _set(phase=True):
    """2 levels x up/down x 2 channels."""
    out = []
    for level in (LEVEL, 1.5):
        for d in ("up", "down"):
            for ch, fn in (("101+Z", 120.0), ("Payload top", 150.0)):
                h = _h(FREQ, fn * (1 - 0.02 * level))
                out.append(MeasuredFRF(FREQ, h if phase else np.abs(h), level, d, ch,
                                       has_phase=phase, source="model"))
    return out


def _refused(fn, *args, match: str = "", **kwargs) -> str:
    """The message of the InputError ``fn`` raises: one line containing ``match``."""
    with pytest.raises(InputError) as info:
        fn(*args, **kwargs)
    msg = str(info.value)
    assert "\n" not in msg, msg
    assert match in msg, msg
    return msg


def _disp_set(phase=True):
    """Constant base displacement: 3 mm (and a bit) and 2 mm x up/down, one channel."""
    return [MeasuredFRF(FREQ, _h(FREQ) if phase else np.abs(_h(FREQ)), None, d, "101+Z",
                        has_phase=phase, source="model", displacement_m=z)
            for z in (DISP, 0.002) for d in ("up", "down")]


def _same(a: MeasuredFRF, b: MeasuredFRF, rtol=0.0):
    assert (a.channel, a.level_g, a.displacement_m, a.direction, a.kind, a.has_phase) == \
        (b.channel, b.level_g, b.displacement_m, b.direction, b.kind, b.has_phase)
    np.testing.assert_array_equal(a.frequency_hz, b.frequency_hz)
    if rtol:
        np.testing.assert_allclose(a.response, b.response, rtol=rtol, atol=0)
    else:
        np.testing.assert_array_equal(a.response, b.response)


def _lab_record(pyuff, func_type=4, num=12, den=12, data=None, x=None, **kw):
    """A dataset 58 as a test lab's software writes it: no level token, node/direction."""
    x = np.arange(5.0, 12.5, 0.5) if x is None else x
    data = _h(x) if data is None else data
    rec = dict(binary=0, id1="Sine test run 12", id2="NONE", id3="12-MAR-24 10:01:02",
               id4="NONE", id5="NONE", func_type=func_type, rsp_node=101, rsp_dir=3,
               ref_node=1, ref_dir=3, abscissa_spacing=1, abscissa_spec_data_type=18,
               ordinate_spec_data_type=num, orddenom_spec_data_type=den, data=data, x=x)
    rec.update(kw)
    return pyuff.prepare_58(**rec)


def _write_lab(path, *records):
    _pyuff().UFF(str(path)).write_sets(list(records), mode="overwrite")
    return path


# --- the data model ----------------------------------------------------------------------

def test_measured_frf_sorts_sweep_order_and_keeps_pairs():
    f = FREQ[::-1]
    fr = MeasuredFRF(f, _h(f), 0.5, "down", "101+Z")
    np.testing.assert_array_equal(fr.frequency_hz, FREQ)
    np.testing.assert_array_equal(fr.response, _h(FREQ))
    np.testing.assert_allclose(fr.phase_deg, np.degrees(np.angle(_h(FREQ))))
    mag = MeasuredFRF(f, np.abs(_h(f)), 0.5, "down", "101+Z", has_phase=False)
    assert mag.response.dtype == float and np.all(np.isnan(mag.phase_deg))
    np.testing.assert_array_equal(mag.magnitude, np.abs(_h(FREQ)))


def test_measured_frf_refuses_bad_fields_in_one_line():
    good = dict(frequency_hz=FREQ, response=_h(FREQ), level_g=0.5, direction="up",
                channel="101+Z", source="test.uff record 3")
    msg = _refused(MeasuredFRF, **{**good, "level_g": -0.5})
    assert msg == ("level_g = -0.5 in test.uff record 3: must be > 0 (base acceleration "
                   "amplitude, g 0-peak)")
    for field, value, needle in [
            ("level_g", float("nan"), "level_g = nan"), ("direction", "sideways", "direction"),
            ("channel", " ", "channel"), ("kind", "mobility", "kind"),
            ("frequency_hz", np.r_[0.0, FREQ[1:]], "frequency_hz[0] = 0.0"),
            ("frequency_hz", np.r_[FREQ[0], FREQ[:-1]], "appears twice"),
            ("response", _h(FREQ)[:3], "3 values for 15 frequencies"),
            ("response", np.r_[np.nan, _h(FREQ)[1:]], "must be finite")]:
        _refused(MeasuredFRF, **{**good, field: value}, match=needle)
    _refused(MeasuredFRF, **{**good, "response": -np.abs(_h(FREQ)), "has_phase": False},
             match=">= 0")


def test_to_xarray_has_the_variables_and_attributes():
    ds = _set()[0].to_xarray()
    assert set(ds.data_vars) == {"magnitude", "phase_deg", "real", "imag"}
    assert ds["frequency"].attrs["units"] == "Hz"
    assert ds.attrs["level_g"] == LEVEL and ds.attrs["units"] == "1"
    assert {"direction", "channel", "kind", "source"} <= set(ds.attrs)
    ds = _set(phase=False)[0].to_xarray()
    assert np.all(np.isnan(ds["phase_deg"])) and np.all(np.isnan(ds["real"]))


def test_select_and_group_by_level():
    frfs = _set()
    msg = _refused(select, frfs, match="--channel NAME")
    assert "2 channels (101+Z, Payload top)" in msg
    assert {fr.channel for fr in select(frfs, "101+Z")} == {"101+Z"}
    assert _refused(select, frfs, "102+Z").endswith("(channels: 101+Z, Payload top)")
    one = select(frfs, "101+Z")
    assert select(one) == one
    groups = group_by_level(frfs)
    assert list(groups) == [LEVEL, 1.5]
    assert [fr.direction for fr in groups[1.5]] == ["up", "up", "down", "down"]


def test_g_is_the_one_of_the_sine_specs():
    from clampband.sine.spec import G0_M_S2

    assert M.G0_M_S2 == G0_M_S2


# --- UFF 58 ------------------------------------------------------------------------------

@pytest.mark.parametrize("phase", [True, False])
def test_uff_round_trip(tmp_path, phase):
    frfs = _set(phase)
    path = write_uff(tmp_path / "model.uff", frfs)
    back = read_uff(path)
    assert len(back) == len(frfs)
    for a, b in zip(frfs, back):
        _same(a, b, rtol=1e-11)  # E20.11 ordinates: 12 significant digits
    assert back[2].source == f"{path} record 3"
    recs = _pyuff().UFF(str(path)).read_sets()
    assert {r["func_type"] for r in recs} == {5}  # transmissibility
    assert {r["ord_data_type"] for r in recs} == {6 if phase else 4}
    assert recs[0]["rsp_node"] == 101 and recs[0]["rsp_dir"] == 3
    assert [p.name for p in tmp_path.iterdir()] == ["model.uff"]  # no temporary left


def test_uff_accelerance_round_trip_and_abscissa_precision(tmp_path):
    f = np.array([5.0, 12.3456789, 100.0])
    fr = MeasuredFRF(f, _h(f) / 80.0, 2.0, "unknown", "7", kind="accelerance")
    back, = read_uff(write_uff(tmp_path / "a.uff", [fr], description="run 4"))
    assert back.kind == "accelerance" and back.channel == "7" and back.direction == "unknown"
    # the abscissa keeps 6 significant digits (E13.5)
    np.testing.assert_allclose(back.frequency_hz, f, rtol=5e-6, atol=0)
    assert back.frequency_hz[1] == 12.3457
    rec = _pyuff().UFF(str(tmp_path / "a.uff")).read_sets(0)
    assert (rec["func_type"], rec["ordinate_spec_data_type"],
            rec["orddenom_spec_data_type"], rec["id1"]) == (4, 12, 13, "run 4")


def test_uff_write_refusals_leave_no_file(tmp_path):
    target = tmp_path / "out.uff"
    target.write_text("old")
    short = MeasuredFRF([10.0], [1.0 + 0j], 0.5, "up", "1")
    _refused(write_uff, target, [_set()[0], short], match="at least 2 frequencies")
    close = MeasuredFRF([1000.001, 1000.002], [1.0, 1.0], 0.5, "up", "1", has_phase=False)
    _refused(write_uff, target, [close], match="6 significant digits")
    _refused(write_uff, target, [MeasuredFRF(FREQ, _h(FREQ), 0.5, "up", "Beschl. ü")],
             match="ASCII")
    assert target.read_text() == "old" and len(list(tmp_path.iterdir())) == 1
    _refused(write_uff, tmp_path / "no" / "out.uff", _set(), match="no folder")
    _refused(write_uff, target, [], match="non-empty list")


def test_uff_lab_file_with_level_given(tmp_path):
    pyuff = _pyuff()
    path = _write_lab(tmp_path / "lab.uff", _lab_record(pyuff))
    fr, = read_uff(path, level_g=0.5)
    assert (fr.channel, fr.level_g, fr.direction, fr.kind, fr.has_phase) == \
        ("101+Z", 0.5, "unknown", "transmissibility", True)
    np.testing.assert_allclose(fr.frequency_hz, np.arange(5.0, 12.5, 0.5), rtol=1e-12)
    np.testing.assert_allclose(fr.response, _h(fr.frequency_hz), rtol=1e-10)
    fr, = read_data(f"{path}@4.903325m/s2,up")
    assert fr.level_g == pytest.approx(0.5) and fr.direction == "up"
    msg = _refused(read_uff, path)
    assert msg == (f"{path} record 1 has no input level: put 'level=0.5g' (or "
                   "'displacement=1mm') in one of its ID lines or give it after the file "
                   "name (--data FILE@0.5g or FILE@1mm)")


def test_uff_time_record_is_refused(tmp_path):
    pyuff = _pyuff()
    t = np.arange(0.0, 0.1, 0.001)
    rec = _lab_record(pyuff, func_type=1, num=12, den=0, data=np.sin(100 * t), x=t,
                      abscissa_spec_data_type=17)
    path = _write_lab(tmp_path / "time.uff", rec)
    msg = _refused(read_uff, path, level_g=0.5)
    assert msg == (f"{path} record 1 is time data (function type 1); clampband reads FRFs "
                   "(function type 4 or 5): export the FRFs of the sine test")


def test_uff_record_kinds_tokens_and_skipped_sets(tmp_path):
    pyuff = _pyuff()
    header = pyuff.prepare_151(model_name="shaker", description="sine test",
                               db_app="lab", date_db_created="01-Jan-24",
                               time_db_created="00:00:00", version_db1=1, version_db2=0,
                               file_type=0, date_db_saved="01-Jan-24",
                               time_db_saved="00:00:00", program="lab",
                               date_db_written="01-Jan-24", time_db_written="00:00:00")
    accel = _lab_record(pyuff, num=12, den=13, id2="level=0.5 g  direction=down",
                        rsp_node=7, rsp_dir=-1)
    coherence = _lab_record(pyuff, func_type=6, num=0, den=0, data=np.ones(15))
    named = _lab_record(pyuff, id4='channel="payload top" level=4.903325m/s^2')
    path = _write_lab(tmp_path / "mixed.uff", header, accel, coherence, named)
    a, b = read_uff(path)
    assert (a.kind, a.level_g, a.direction, a.channel, a.source) == \
        ("accelerance", 0.5, "down", "7-X", f"{path} record 2")
    assert (b.kind, b.channel, b.source) == ("transmissibility", "payload top",
                                             f"{path} record 4")
    assert b.level_g == pytest.approx(0.5)
    # a level given with the file must agree with the records' own
    _refused(read_uff, path, level_g=0.8, match="remove one of them")
    assert len(read_uff(path, level_g=0.5)) == 2
    _refused(read_uff, path, direction="up", match="direction = 'down'")
    # no FRF at all
    only = _write_lab(tmp_path / "coh.uff", header, coherence)
    msg = _refused(read_uff, only, level_g=0.5, match="no FRF")
    assert "1 x dataset 151, 1 x dataset 58 function type 6" in msg


@pytest.mark.parametrize("kw, needle", [
    (dict(num=12, den=0), "acceleration / unknown (ordinate data types 12 / 0)"),
    (dict(num=8, den=13), "displacement / excitation force"),
    (dict(abscissa_spec_data_type=20), "abscissa data type 20 (order)"),
    (dict(id2="level=0.5"), "expected a number and its unit"),
    (dict(id2="level=0.5g", id3="level=0.6g"), "two different level tokens"),
    (dict(id2="direction=left"), "direction = 'left'"),
])
def test_uff_bad_records(tmp_path, kw, needle):
    path = _write_lab(tmp_path / "bad.uff", _lab_record(_pyuff(), **kw))
    assert "record 1" in _refused(read_uff, path, level_g=0.5, match=needle)


def test_uff_transmissibility_of_forces_is_refused(tmp_path):
    # pyuff writes function type 4 at most: made 5 as write_uff makes it
    path = _write_lab(tmp_path / "t5.uff", _lab_record(_pyuff(), num=12, den=13))
    _set_transmissibility(path, [True])
    _refused(read_uff, path, level_g=0.5, match="function type 5 of acceleration / "
                                                "excitation force")


def test_uff_negative_magnitude_and_garbage(tmp_path):
    pyuff = _pyuff()
    path = _write_lab(tmp_path / "neg.uff", _lab_record(pyuff, data=-np.ones(15)))
    _refused(read_uff, path, level_g=0.5, match=">= 0 (a magnitude)")
    text = tmp_path / "notes.uff"
    text.write_text("frequency,magnitude\n1,2\n")
    _refused(read_uff, text, level_g=0.5, match="found: no UFF record")
    _refused(read_uff, tmp_path / "none.uff", match="no such file")


# --- CSV ---------------------------------------------------------------------------------

CSV_POLAR = """\
# sine test 2024-03-12, control accelerometer on the shaker table
# H = payload / control
Frequency_Hz,Magnitude,Phase_deg,Level_g,Direction,Channel
5,1.01,-0.5,0.5,up,101+Z
10,1.05,-1.5,0.5,up,101+Z
5,1.02,-0.6,0.5,up,102+Z

10,1.06,-1.6,0.5,up,102+Z
20,1.3,-5,1.0,down,101+Z
10,1.07,-1.2,1.0,down,101+Z
"""


def test_csv_magnitude_phase_groups_rows(tmp_path):
    path = tmp_path / "levels.csv"
    path.write_text(CSV_POLAR)
    frfs = read_csv(path)
    assert [(fr.channel, fr.level_g, fr.direction) for fr in frfs] == \
        [("101+Z", 0.5, "up"), ("102+Z", 0.5, "up"), ("101+Z", 1.0, "down")]
    assert [fr.source for fr in frfs] == [f"{path} rows 4-5", f"{path} rows 6-8",
                                          f"{path} rows 9-10"]
    down = frfs[2]  # given in sweep order, sorted
    np.testing.assert_array_equal(down.frequency_hz, [10.0, 20.0])
    np.testing.assert_allclose(down.magnitude, [1.07, 1.3])
    np.testing.assert_allclose(down.phase_deg, [-1.2, -5.0])
    assert all(fr.has_phase for fr in frfs)


def test_csv_real_imag_round_trip_and_defaults(tmp_path):
    frfs = _set() + [MeasuredFRF(FREQ, _h(FREQ) / 50, 0.7, "unknown", "F, drive",
                                 kind="accelerance")]
    back = read_csv(write_csv(tmp_path / "a.csv", frfs))
    for a, b in zip(frfs, back, strict=True):
        _same(a, b)  # exact: repr of float64
    mags = _set(phase=False)
    for a, b in zip(mags, read_csv(write_csv(tmp_path / "m.csv", mags)), strict=True):
        _same(a, b)
    mixed = read_csv(write_csv(tmp_path / "x.csv", [frfs[0], mags[1]]))
    assert [fr.has_phase for fr in mixed] == [True, False]
    _same(mags[1], mixed[1])
    np.testing.assert_allclose(mixed[0].response, frfs[0].response, rtol=1e-14)
    # no level, direction, channel columns: from the arguments and defaults
    path = tmp_path / "bare.csv"
    path.write_text("frequency_hz,real,imag\n5,1.0,0.0\n10,1.1,-0.1\n")
    fr, = read_csv(path, level_g=0.3, direction="down")
    assert (fr.channel, fr.level_g, fr.direction, fr.kind) == \
        ("response", 0.3, "down", "transmissibility")
    assert _refused(read_csv, path) == (f"{path} row 2 has no input level: add a level_g "
                                        "(or displacement_m) column or give it after the "
                                        "file name (--data FILE@0.5g or FILE@1mm)")
    path.write_text("frequency_hz,magnitude,level_m_s2\n5,1.0,4.903325\n10,1.1,4.903325\n")
    fr, = read_csv(path)
    assert fr.level_g == pytest.approx(0.5) and not fr.has_phase


@pytest.mark.parametrize("text, needle", [
    ("frequency_hz,magnitude,level_g\n5,1,0.5\n\n10,abc,0.5\n",
     "row 4: magnitude = 'abc' is not a number"),
    ("# c\nfrequency_hz,magnitude,level_g\n5,1,0.5\n7,1,-2\n",
     "row 4: level_g = '-2' must be > 0"),
    ("frequency_hz,magnitude,level_g\n5,1,0.5\n5,nan,0.5\n",
     "row 3: magnitude = 'nan' is not a finite number"),
    ("frequency_hz,magnitude,level_g\n5,1,0.5\n5,2,0.5\n", "appears twice"),
    ("magnitude,level_g\n1,0.5\n", "missing column 'frequency_hz'"),
    ("frequency_hz,real,level_g\n5,1,0.5\n", "missing column 'imag'"),
    ("frequency_hz,level_g\n5,0.5\n", "missing the response columns"),
    ("frequency_hz,magnitude,real,imag\n5,1,1,0\n", "not both"),
    ("frequency_hz;magnitude\n5;1\n", "columns are separated by commas"),
    ("frequency_hz,magnitude,coherence\n5,1,1\n", "unknown column 'coherence'"),
    ("frequency_hz,magnitude,level_g,direction\n5,1,0.5,sideways\n",
     "direction = 'sideways' in"),
    ("frequency_hz,magnitude,level_g\n5,1,0.5,9\n", "row 2: 4 cells for 3 columns"),
    ("frequency_hz,magnitude,phase_deg,level_g\n5,1,10,0.5\n7,1,,0.5\n",
     "row 3: phase_deg is empty here but not on row 2"),
    ("# only comments\n", "empty"),
    ("frequency_hz,magnitude\n", "no data rows"),
    # at constant displacement
    ("frequency_hz,magnitude,level_g,displacement_m\n5,1,0.5,0.001\n",
     "row 2: level_g and displacement_m both given: a row is at constant acceleration or "
     "at constant displacement, leave one empty"),
    ("frequency_hz,magnitude,level_m_s2,displacement_m\n5,1,4.9,0.001\n",
     "row 2: level_m_s2 and displacement_m both given"),
    ("frequency_hz,magnitude,displacement_m\n5,1,0.001\n7,1,-1\n",
     "row 3: displacement_m = '-1' must be > 0"),
    ("frequency_hz,magnitude,displacement_m\n5,1,1mm\n", "displacement_m = '1mm' is not a"),
    ("frequency_hz,magnitude,level_g,displacement_m\n5,1,,\n", "row 2 has no input level"),
])
def test_csv_errors_name_the_row_and_column(tmp_path, text, needle):
    path = tmp_path / "test.csv"
    path.write_text(text)
    msg = _refused(read_csv, path, match=needle)
    assert str(path) in msg and ("row" in msg or "empty" in msg)


def test_csv_write_refusals(tmp_path):
    fr = _set()[0]
    _refused(write_csv, tmp_path / "a.csv", [fr, fr], match="one per channel")
    _refused(write_csv, tmp_path / "no" / "a.csv", [fr], match="no folder")
    assert list(tmp_path.iterdir()) == []


# --- NetCDF ------------------------------------------------------------------------------

def test_netcdf_round_trip(tmp_path):
    frfs = _set() + _set(phase=False) + [
        MeasuredFRF(FREQ, _h(FREQ) / 50, 0.7, "unknown", "drive", kind="accelerance")]
    path = write_netcdf(tmp_path / "t.nc", frfs)
    back = read_netcdf(path)
    for a, b in zip(frfs, back, strict=True):
        _same(a, b)
    assert back[3].source == f"{path} record 4"
    unknown = write_netcdf(tmp_path / "u.nc", frfs[-1:])
    assert read_netcdf(unknown, direction="down")[0].direction == "down"  # none: given
    _refused(read_netcdf, path, direction="down", match="direction = 'up' in the file")
    _refused(read_netcdf, path, level_g=2.0, match="remove one of them")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds.attrs["clampband_testdata"] == 1
        assert int(ds["point_count"].sum()) == ds.sizes["point"]


def test_netcdf_other_files_refused(tmp_path):
    foreign = tmp_path / "other.nc"
    xr.Dataset({"x": ("t", np.arange(3.0))}).to_netcdf(foreign, engine="h5netcdf")
    _refused(read_netcdf, foreign, match="is not a test-data NetCDF file")
    text = tmp_path / "text.nc"
    text.write_text("not netcdf")
    _refused(read_netcdf, text, match="cannot be read as NetCDF-4")
    _refused(write_netcdf, tmp_path / "no" / "t.nc", _set(), match="no folder")


def test_netcdf_reads_a_sine_result(tmp_path):
    # the layout of 'clampband sine --out' (cli/sine_cmd._dataset): the stepped responses
    # along direction (up, down), the input level per frequency (here a displacement band
    # below 6.3 Hz, then 0.8 g)
    f = np.array([5.0, 5.6, 6.3, 10.0, 20.0, 40.0])
    inp = np.array([0.50, 0.63, 0.8, 0.8, 0.8, 0.8])
    pay = inp * np.abs(_h(f, 30.0))
    pay_down = pay.copy()
    pay_down[4] = np.nan  # a point that did not converge
    ds = xr.Dataset({"payload_fundamental_g": (("direction", "frequency"),
                                               np.vstack([pay, pay_down])),
                     "input_g": (("direction", "frequency"), np.vstack([inp, inp])),
                     "swept_up_payload_fundamental_g": ("swept_up_frequency", [1.0])},
                    coords={"frequency": f, "direction": ["up", "down"]},
                    attrs={"spec_name": "x"})
    ds.to_netcdf(tmp_path / "sine.nc", engine="h5netcdf")
    frfs = read_data(str(tmp_path / "sine.nc"))
    assert [(fr.direction, fr.level_g, fr.frequency_hz.size) for fr in frfs] == \
        [("up", 0.5, 1), ("up", 0.63, 1), ("up", 0.8, 4),
         ("down", 0.5, 1), ("down", 0.63, 1), ("down", 0.8, 3)]
    up = frfs[2]
    assert (up.channel, up.has_phase, up.kind) == ("payload", False, "transmissibility")
    np.testing.assert_allclose(up.magnitude, np.abs(_h(f[2:], 30.0)), rtol=1e-12)
    one = ds.isel(direction=0, drop=True).drop_vars("swept_up_payload_fundamental_g")
    one.attrs["direction"] = "up"
    one.to_netcdf(tmp_path / "one.nc", engine="h5netcdf")
    assert [fr.direction for fr in read_netcdf(tmp_path / "one.nc")] == ["up"] * 3


# --- the --data argument -----------------------------------------------------------------

def test_parse_data_argument(tmp_path):
    assert parse_data_argument("test.uff") == (Path("test.uff"), None, None, None)
    path, level, disp, d = parse_data_argument("low.uff@0.2g")
    assert (str(path), level, disp, d) == ("low.uff", 0.2, None, None)
    path, level, disp, d = parse_data_argument("low.uff@1.96m/s2,up")
    assert (str(path), d) == ("low.uff", "up") and level == pytest.approx(1.96 / 9.80665)
    assert parse_data_argument("a.csv@0.5 g, down")[1:] == (0.5, None, "down")
    assert parse_data_argument("a.csv@4.9m/s^2").level_g == pytest.approx(4.9 / 9.80665)
    assert parse_data_argument("a.csv@up")[1:] == (None, None, "up")
    weird = tmp_path / "run@0.5g.csv"  # an existing file: the whole text is the path
    weird.write_text("")
    assert parse_data_argument(str(weird)) == (weird, None, None, None)
    assert parse_data_argument(tmp_path / "x@1g") == (tmp_path / "x@1g", None, None, None)
    # an '@' in a path that is not a level, the part before it no file: all of it a path
    assert parse_data_argument("me@host/data.uff") == (Path("me@host/data.uff"),
                                                        None, None, None)
    real = tmp_path / "low.uff"
    real.write_text("")
    for bad, needle in [("0.5", "expected a number and its unit"), ("0.5kg", "unit"),
                        ("-1g", "must be > 0"), ("0.5g,left", "direction = 'left'"),
                        ("0.5g,up,x", "FILE@LEVEL[,DIRECTION]"), ("", "FILE@LEVEL"),
                        ("-1mm", "displacement '-1mm'"), ("0mm", "must be > 0"),
                        ("1cm", "mm or m (a base displacement"), ("1mm,left", "'left'")]:
        _refused(parse_data_argument, f"{real}@{bad}", match=needle)


def test_parse_data_argument_displacement():
    arg = parse_data_argument("sweep.uff@1mm")
    assert isinstance(arg, DataArgument)
    assert arg == DataArgument(Path("sweep.uff"), None, 0.001, None)
    assert (arg.path, arg.level_g, arg.displacement_m, arg.direction) == \
        (Path("sweep.uff"), None, 0.001, None)
    assert parse_data_argument("sweep.uff@1 mm, down")[1:] == (None, 0.001, "down")
    assert parse_data_argument("sweep.uff@0.001m,up")[1:] == (None, 0.001, "up")
    assert parse_data_argument("sweep.uff@1.1mm").displacement_m == 0.0011  # in decimal
    assert parse_data_argument("sweep.uff@0.3mm").displacement_m == 0.0003
    assert parse_data_argument("sweep.uff@2.5MM").displacement_m == 0.0025
    # m/s2 is an acceleration, m a displacement
    assert parse_data_argument("a.uff@9.80665m/s2")[1:] == (1.0, None, None)


def test_read_data_dispatch(tmp_path):
    frfs = _set()
    write_uff(tmp_path / "a.uff", frfs)
    write_csv(tmp_path / "a.csv", frfs)
    write_netcdf(tmp_path / "a.nc", frfs)
    for name in ("a.uff", "a.csv", "a.nc"):
        got = read_data(str(tmp_path / name), channel="Payload top")
        assert len(got) == 4 and {fr.channel for fr in got} == {"Payload top"}
        msg = _refused(read_data, str(tmp_path / name), match="pass --channel NAME")
        assert "101+Z, Payload top" in msg
    (tmp_path / "a.unv").write_bytes((tmp_path / "a.uff").read_bytes())
    assert len(read_data(tmp_path / "a.unv", channel="101+Z")) == 4
    _refused(read_data, str(tmp_path / "a.uff@0.5g"), channel="101+Z",
             match="remove one of them")
    _refused(read_data, str(tmp_path / "a.xlsx"), match="allowed .uff, .unv, .uf, .csv, .nc")
    _refused(read_data, str(tmp_path / "missing.uff@0.5g"), match="no such file")
    _refused(read_data, str(tmp_path / "missing.csv"), match="no such file")


# --- sweeps at constant base displacement ------------------------------------------------

def test_displacement_frf_fields_and_input_acceleration():
    fr = MeasuredFRF(FREQ, _h(FREQ), None, "up", "101+Z", displacement_m=0.001)
    assert (fr.level_g, fr.displacement_m) == (None, 0.001)
    assert fr.level_text == "1 mm" and fr.label() == "101+Z at 1 mm, up"
    a = fr.input_acceleration_g()
    np.testing.assert_allclose(a, 0.001 * (2 * np.pi * FREQ) ** 2 / 9.80665, rtol=1e-15)
    assert fr.input_acceleration_g(10.0) == pytest.approx(0.001 * (20 * np.pi) ** 2 / 9.80665)
    assert isinstance(fr.input_acceleration_g(10.0), float)
    assert fr.input_acceleration_g([[5.0, 10.0]]).shape == (1, 2)
    acc = MeasuredFRF(FREQ, _h(FREQ), 0.5, "up", "101+Z")
    assert acc.displacement_m is None and acc.level_text == "0.5 g"
    assert acc.label() == "101+Z at 0.5 g, up"
    np.testing.assert_array_equal(acc.input_acceleration_g(), np.full(FREQ.size, 0.5))
    assert acc.input_acceleration_g(100.0) == 0.5
    assert MeasuredFRF(FREQ, _h(FREQ), None, "up", "x", displacement_m=2.5e-5).level_text \
        == "0.025 mm"
    # to_xarray: the attribute of the one given, no None attribute
    ds = fr.to_xarray()
    assert ds.attrs["displacement_m"] == 0.001 and "level_g" not in ds.attrs
    assert "displacement_m" not in acc.to_xarray().attrs
    assert None not in ds.attrs.values()


def test_displacement_frf_refusals_in_one_line():
    good = dict(frequency_hz=FREQ, response=_h(FREQ), level_g=None, direction="up",
                channel="101+Z", source="test.uff record 3")
    msg = _refused(MeasuredFRF, **{**good, "level_g": 0.5, "displacement_m": 0.001})
    assert msg == ("level_g = 0.5 and displacement_m = 0.001 in test.uff record 3: give one "
                   "of them (a sweep at constant base acceleration or at constant base "
                   "displacement), not both")
    msg = _refused(MeasuredFRF, **good)
    assert msg == ("no input level in test.uff record 3: give level_g (base acceleration, g "
                   "0-peak) or displacement_m (base displacement, m 0-peak)")
    for value in (-0.001, 0.0, float("nan"), float("inf"), True, "1mm"):
        _refused(MeasuredFRF, **{**good, "displacement_m": value},
                 match=f"displacement_m = {value!r} in test.uff record 3: must be finite "
                       "and > 0")


def test_group_by_level_keeps_displacements_apart():
    acc = _set()
    disp = _disp_set()
    # a displacement of 0.3 m and a level of 0.3 g: different keys
    odd = MeasuredFRF(FREQ, _h(FREQ), None, "up", "101+Z", displacement_m=LEVEL)
    groups = group_by_level(disp + [odd] + acc)
    assert list(groups) == [LEVEL, 1.5, ("displacement_m", 0.002), ("displacement_m", DISP),
                            ("displacement_m", LEVEL)]
    assert groups[("displacement_m", DISP)] == disp[:2]
    assert groups[LEVEL] == acc[:4] and groups[("displacement_m", LEVEL)] == [odd]
    assert M.level_key(disp[0]) == ("displacement_m", DISP) and M.level_key(acc[0]) == LEVEL


@pytest.mark.parametrize("phase", [True, False])
def test_uff_displacement_round_trip(tmp_path, phase):
    frfs = _disp_set(phase) + _set(phase)[:2]
    path = write_uff(tmp_path / "model.uff", frfs)
    back = read_uff(path)
    for a, b in zip(frfs, back, strict=True):
        _same(a, b, rtol=1e-11)
    rec = _pyuff().UFF(str(path)).read_sets(0)
    assert rec["id2"].startswith(f"displacement={DISP!r}m direction=up")
    assert "level=" not in rec["id2"]
    # a displacement given with the file must agree with the records' own
    one = write_uff(tmp_path / "one.uff", frfs[:1])
    assert read_data(f"{one}@3.0000000000000005mm")[0].displacement_m == DISP
    _refused(read_data, f"{one}@1mm", match="remove one of them")
    _refused(read_data, f"{one}@0.5g",
             match="displacement = 0.0030000000000000005 m in the file but level 0.5 g given")
    _refused(read_uff, one, level_g=0.5, displacement_m=0.001, match="give one of them")
    _refused(read_uff, one, displacement_m=-1.0, match="displacement_m = -1.0")


def test_uff_lab_file_displacement_tokens(tmp_path):
    pyuff = _pyuff()
    recs = [_lab_record(pyuff, id2="displacement=1mm direction=up"),
            _lab_record(pyuff, id3="displacement=0.5 mm", id4="displacement=0.0005m"),
            _lab_record(pyuff, id2="displacement=0.002m, channel=drive")]
    path = _write_lab(tmp_path / "disp.uff", *recs)
    a, b, c = read_uff(path)
    assert (a.displacement_m, a.level_g, a.direction, a.channel) == (0.001, None, "up", "101+Z")
    assert b.displacement_m == 0.0005 and c.displacement_m == 0.002 and c.channel == "drive"
    # a given level for records with a displacement: refused
    _refused(read_uff, path, level_g=0.5, match="in the file but level 0.5 g given")
    # the record without any level takes the displacement given with the file
    lab = _write_lab(tmp_path / "lab.uff", _lab_record(pyuff))
    fr, = read_data(f"{lab}@2mm,down")
    assert (fr.level_g, fr.displacement_m, fr.direction) == (None, 0.002, "down")
    fr, = read_uff(lab, displacement_m=0.002)
    assert fr.displacement_m == 0.002 and fr.label() == "101+Z at 2 mm, unknown"


@pytest.mark.parametrize("kw, needle", [
    (dict(id2="level=0.5g displacement=1mm"),
     "record 1: both a level and a displacement token in its ID lines (level=0.5g, "
     "displacement=0.001m): a sweep is at constant acceleration or at constant "
     "displacement, remove one"),
    (dict(id2="level=0.5g", id3="displacement=1 mm"), "both a level and a displacement"),
    (dict(id2="displacement=1"), "displacement '1' in"),
    (dict(id2="displacement=1cm"), "expected a number and its unit, mm or m"),
    (dict(id2="displacement=1g"), "expected a number and its unit, mm or m"),
    (dict(id2="displacement=-1mm"), "must be > 0"),
    (dict(id2="displacement=1mm", id3="displacement=2mm"), "two different displacement"),
])
def test_uff_bad_displacement_tokens(tmp_path, kw, needle):
    path = _write_lab(tmp_path / "bad.uff", _lab_record(_pyuff(), **kw))
    assert "record 1" in _refused(read_uff, path, match=needle)


def test_csv_displacement_round_trip_and_column(tmp_path):
    frfs = _disp_set() + _set()[:2]
    path = write_csv(tmp_path / "d.csv", frfs)
    back = read_csv(path)
    for a, b in zip(frfs, back, strict=True):
        _same(a, b)  # exact
    text = path.read_text()
    assert "frequency_hz,real,imag,level_g,displacement_m,direction,channel,kind" in text
    only = write_csv(tmp_path / "o.csv", _disp_set(phase=False))
    assert "level_g" not in only.read_text()
    for a, b in zip(_disp_set(phase=False), read_csv(only), strict=True):
        _same(a, b)
    # the displacement given with the file, and the @1mm form
    bare = tmp_path / "bare.csv"
    bare.write_text("frequency_hz,magnitude\n5,1.0\n10,1.1\n")
    fr, = read_data(f"{bare}@1mm,up")
    assert (fr.level_g, fr.displacement_m, fr.direction) == (None, 0.001, "up")
    fr, = read_csv(bare, displacement_m=0.003)
    assert fr.displacement_m == 0.003
    _refused(read_csv, only, level_g=0.5, match="in the file but level 0.5 g given")
    _refused(read_csv, bare, level_g=0.5, displacement_m=0.001, match="give one of them")


def test_netcdf_displacement_round_trip_and_old_files(tmp_path):
    frfs = _disp_set() + _set(phase=False)[:2]
    path = write_netcdf(tmp_path / "d.nc", frfs)
    back = read_netcdf(path)
    for a, b in zip(frfs, back, strict=True):
        _same(a, b)
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        disp = ds["displacement_m"].values
        level = ds["level_g"].values
        assert ds["displacement_m"].attrs["units"] == "m"
    np.testing.assert_array_equal(disp[:4], [DISP, DISP, 0.002, 0.002])
    assert np.all(np.isnan(disp[4:])) and np.all(np.isnan(level[:4]))
    np.testing.assert_array_equal(level[4:], [LEVEL, LEVEL])
    _refused(read_netcdf, path, level_g=LEVEL, match="in the file but level")
    one = write_netcdf(tmp_path / "one.nc", frfs[:1])
    assert read_netcdf(one, displacement_m=DISP)[0].displacement_m == DISP
    _refused(read_netcdf, one, displacement_m=0.002, match="remove one of them")
    # a file of before displacement_m (no such variable): all at constant acceleration
    old = tmp_path / "old.nc"
    with xr.open_dataset(write_netcdf(tmp_path / "acc.nc", _set()), engine="h5netcdf") as ds:
        ds.load()
    ds.drop_vars("displacement_m").to_netcdf(old, engine="h5netcdf")
    for a, b in zip(_set(), read_netcdf(old), strict=True):
        _same(a, b)
    _refused(read_data, f"{old}@1mm", channel="101+Z",
             match="level = 0.30000000000000004 g in the file but displacement 0.001 m")

