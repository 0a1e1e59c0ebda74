"""Study runner: backends give identical Datasets, the cache resumes and self-checks."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from clampband.parameters import ParameterError
from clampband.studies.cache import CaseCache
from clampband.studies.features import StudyError
from clampband.studies.runner import Study, parse_grid_option, parse_values, run_study

TINY_SWEEP = {"f_min": 90.0, "f_max": 160.0, "step": 10.0, "refine_step": 1.0}


def tiny_study():
    return Study.grid_study({"alpha": [12.0, 18.0], "S": [15e3, 35e3]}, "sweep", TINY_SWEEP)


def test_parse_values_forms_and_errors():
    assert np.allclose(parse_values("alpha", "10:12:1"), [10, 11, 12])
    assert np.allclose(parse_values("S", "1e3,2e3"), [1e3, 2e3])
    assert parse_grid_option("t0=0.02")[0] == "t0"
    with pytest.raises(StudyError, match="empty range"):
        parse_values("alpha", "20:10:1")
    with pytest.raises(StudyError, match="empty range"):
        parse_values("alpha", "10:20:0")
    with pytest.raises(ParameterError, match="unknown parameter 'alfa'"):
        parse_values("alfa", "10:20:1")
    with pytest.raises(ParameterError, match="case alpha=5"):
        Study.grid_study({"alpha": [5.0, 15.0]}, "static")


def test_grid_dataset_layout_and_units():
    ds = run_study(tiny_study(), backend="serial", cache=False).dataset
    assert ds["resonance_hz"].dims == ("alpha", "S")
    assert ds["jumps_up_hz"].dims == ("alpha", "S", "jump")
    assert ds["resonance_hz"].attrs["units"] == "Hz"
    assert ds["slip_margin_N"].attrs["units"] == "N"
    assert ds["alpha"].attrs["units"] == "deg"
    assert (ds["status"] == "ok").all()
    # the slip margin is T_max - max T by definition
    np.testing.assert_allclose(ds["slip_margin_N"], ds["slip_capacity_N"] - ds["tension_max_N"])


def test_serial_local_cluster_and_scheduler_address_agree(tmp_path):
    distributed = pytest.importorskip("distributed")
    from clampband.studies.backends import DaskBackend

    serial = run_study(tiny_study(), backend="serial", cache=False).dataset
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        res = run_study(tiny_study(), backend=cluster.scheduler_address, cache=False)
        assert res.n_computed == 4
        xr.testing.assert_identical(serial, res.dataset)
    with DaskBackend(n_workers=2) as be:  # the default kind of backend: a local cluster
        local = run_study(tiny_study(), backend=be, cache=tmp_path).dataset
    xr.testing.assert_identical(serial, local)
    # the cached copy (written by the client from worker results) is identical too
    again = run_study(tiny_study(), backend="serial", cache=tmp_path)
    assert again.n_computed == 0 and again.n_cached == 4
    xr.testing.assert_identical(serial, again.dataset)


def test_unreachable_scheduler_fails_fast():
    pytest.importorskip("distributed")
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="cannot reach the Dask scheduler"):
        run_study(tiny_study(), backend="tcp://127.0.0.1:9", cache=False)
    assert time.perf_counter() - t0 < 15


def test_cache_repeat_costs_nothing_and_corruption_is_recomputed(tmp_path):
    st = tiny_study()
    first = run_study(st, backend="serial", cache=tmp_path)
    assert (first.n_computed, first.n_cached) == (4, 0)
    files = sorted(tmp_path.glob("??/*.json"))
    assert len(files) == 4
    again = run_study(st, backend="serial", cache=tmp_path)
    assert (again.n_computed, again.n_cached, again.n_corrupted) == (0, 4, 0)
    # damage two entries: one truncated, one with a changed number (checksum mismatch)
    files[0].write_text(files[0].read_text()[:40])
    entry = json.loads(files[1].read_text())
    entry["result"]["features"]["resonance_hz"] += 1.0
    files[1].write_text(json.dumps(entry))
    fixed = run_study(st, backend="serial", cache=tmp_path)
    assert (fixed.n_computed, fixed.n_cached, fixed.n_corrupted) == (2, 2, 2)
    xr.testing.assert_identical(first.dataset, fixed.dataset)
    # and the entries were rewritten whole
    cache = CaseCache(tmp_path)
    assert all(cache.load(f.stem) is not None for f in files)


def test_interrupted_study_resumes(tmp_path):
    cache = tmp_path / "cache"
    # 2 Hz steps: the study takes about 15 s here, so that it is caught part-way (with
    # 10 Hz steps it took 3 s and could end between two looks at the cache)
    args = [sys.executable, "-m", "clampband", "study", "run", "--grid", "alpha=10:17:1",
            "--band", "20:600:2", "--serial", "--cache", str(cache), "--json", "--quiet"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    n_at_kill = 0
    t0 = time.time()
    try:
        while time.time() - t0 < 300:  # a loaded machine: two cases may take minutes
            # finished entries only: an entry being written is a hidden temporary file
            # beside it, which pathlib's glob also matches
            n_at_kill = len([p for p in cache.glob("??/*.json") if not p.name.startswith(".")])
            if n_at_kill >= 2 or proc.poll() is not None:
                break
            time.sleep(0.01)
    finally:
        proc.kill()
        proc.wait()
    assert 2 <= n_at_kill < 8, ("the study was not interrupted part-way",
                                proc.returncode, proc.stderr.read()[-2000:])
    out = subprocess.run(args, capture_output=True, text=True, timeout=300)
    resumed = json.loads(out.stdout)
    # exit 1 when a case is partial (some steady states did not converge)
    statuses = resumed["dataset"]["data_vars"]["status"]["data"]
    complete = all(st == "ok" for st in statuses)
    assert out.returncode == (0 if complete else 1), out.stderr
    assert "Traceback" not in out.stderr
    assert resumed["study"]["cases_cached"] >= n_at_kill
    assert resumed["study"]["cases_computed"] == 8 - resumed["study"]["cases_cached"]
    fresh = run_study(Study.grid_study({"alpha": np.arange(10.0, 18.0)}, "sweep",
                                       {"f_min": 20.0, "f_max": 600.0, "step": 2.0}),
                      backend="serial", cache=False).dataset
    got = xr.Dataset.from_dict(resumed["dataset"])
    for name in ("resonance_hz", "resonance_amplitude_m", "gap_max_m"):
        np.testing.assert_array_equal(got[name].values, fresh[name].values)


# --- a bad cache entry is recomputed, replaced, and its reason said ---------------------
def _static_study():
    return Study.grid_study({"alpha": [12.0, 14.0, 16.0, 18.0, 20.0, 22.0]}, "static",
                            {"load_max": 50e3})


def test_bad_cache_entries_are_recomputed_replaced_and_explained(tmp_path):
    from pathlib import Path

    from clampband.studies.cache import collect_problems, describe_problems

    st = _static_study()
    first = run_study(st, backend="serial", cache=tmp_path)
    files = sorted(tmp_path.glob("??/*.json"))
    assert len(files) == 6
    other = files[5].read_text()
    files[0].unlink()
    files[0].mkdir()                                    # a folder in place of the entry
    (files[0] / "inside").write_text("x")
    files[1].write_text("{not json")
    entry = json.loads(files[2].read_text())
    entry["result"]["status"] = "tampered"
    files[2].write_text(json.dumps(entry))              # checksum mismatch
    files[3].write_text(other)                          # another key's entry
    files[4].unlink()
    files[4].symlink_to(files[4])                       # unreadable: a link to itself
    with collect_problems() as found:
        fixed = run_study(st, backend="serial", cache=tmp_path)
    reasons = {Path(p).name: r for p, r in found}
    assert reasons == {files[0].name: "is a folder", files[1].name: "not valid JSON",
                       files[2].name: "checksum mismatch",
                       files[3].name: "belongs to another key",
                       files[4].name: "unreadable: Too many levels of symbolic links"}
    assert (fixed.n_computed, fixed.n_cached, fixed.n_corrupted) == (5, 1, 5)
    assert "1 is a folder" in describe_problems(found)
    xr.testing.assert_identical(first.dataset, fixed.dataset)
    # every bad entry file was replaced; the folder was not the cache's: it is left as it
    # is, with what is inside, and its case is computed again each time (not stored)
    again = run_study(st, backend="serial", cache=tmp_path)
    assert (again.n_computed, again.n_cached, again.n_corrupted) == (1, 5, 1)
    assert files[0].is_dir() and (files[0] / "inside").read_text() == "x"
    assert all(f.is_file() and not f.is_symlink() for f in files[1:])


def test_cache_ignores_temp_files_and_a_file_in_place_of_its_folder(tmp_path):
    key = "ab" + "0" * 62
    cache = CaseCache(tmp_path)
    cache.store(key, {"status": "ok", "features": {}})
    stale = tmp_path / "ab" / f".{key}.json.tmp-host-1-0123abcd.json"
    stale.write_text("{half")
    assert len(cache) == 1 and cache.load(key) == {"status": "ok", "features": {}}
    key2 = "cd" + "0" * 62
    (tmp_path / "cd").write_text("not a folder")
    assert cache.load(key2) is None and cache.problems[key2] == "its folder is a file"
    # the file is not the cache's: kept, and the entry not stored
    assert cache.store(key2, {"status": "ok", "features": {}}) is None
    assert (tmp_path / "cd").read_text() == "not a folder" and cache.load(key2) is None


def test_study_command_says_what_was_wrong_with_the_cache(tmp_path):
    from clampband.cli import main

    cache = tmp_path / "cache"
    args = ["study", "run", "--grid", "alpha=12,18", "--analysis", "static", "--serial",
            "--cache", str(cache)]
    assert main(args) == 0
    entries = sorted(cache.glob("??/*.json"))
    entries[0].unlink()
    entries[0].mkdir()
    entries[1].write_text("[]")
    proc = subprocess.run([sys.executable, "-m", "clampband", *args], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    notes = [ln for ln in proc.stderr.splitlines() if "cache entries ignored" in ln]
    assert notes == ["note: cache entries ignored and recomputed: 1 is a folder, "
                     "1 not a cache entry"] or notes == [
        "note: cache entries ignored and recomputed: 1 not a cache entry, 1 is a folder"]
    assert entries[0].is_dir() and all(e.is_file() for e in entries[1:])  # folder kept
