"""Output folders: boresight replaces or fills only folders it wrote itself (they carry a
``.boresight`` marker), never a user's folder or file."""

import json

import pytest
from clitools import cli, one_error_line, snapshot

import boresight.io as bio
from boresight.config import ScenarioError, load_scenario
from boresight.studies import StudyError, load_study, run_sweep


def user_folder(tmp_path, name="mine"):
    d = tmp_path / name
    d.mkdir()
    (d / "notes.txt").write_text("three weeks of field notes\n")
    return d


# --- atomic_dir ------------------------------------------------------------------------------
def test_atomic_dir_marks_the_folder_and_replaces_only_its_own_kind(tmp_path):
    final = tmp_path / "out"
    with bio.atomic_dir(final, "run") as tmp:
        (tmp / "a.txt").write_text("1")
    assert (final / ".boresight").read_text() == "boresight run\n"
    with bio.atomic_dir(final, "run") as tmp:
        (tmp / "b.txt").write_text("2")
    assert sorted(p.name for p in final.iterdir()) == [".boresight", "b.txt"]
    before = snapshot(tmp_path)
    with pytest.raises(bio.OutputFolderError, match="is a boresight run folder, not an "
                                                    "estimator table folder"):
        with bio.atomic_dir(final, "estimators"):
            pytest.fail("the block must not run")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("where", ["folder", "file", "under a file"])
def test_atomic_dir_refuses_what_boresight_did_not_write_and_writes_nothing(tmp_path, where):
    user_folder(tmp_path)
    (tmp_path / "afile").write_text("keep me\n")
    final = {"folder": tmp_path / "mine", "file": tmp_path / "afile",
             "under a file": tmp_path / "afile" / "sub"}[where]
    before = snapshot(tmp_path)
    with pytest.raises(bio.OutputFolderError) as exc:
        with bio.atomic_dir(final, "run"):
            pytest.fail("the block must not run")
    msg = str(exc.value)
    assert "\n" not in msg and str(final) in msg and "not" in msg
    if where != "under a file":
        assert "not a boresight output folder" in msg and "will not be replaced" in msg
    assert snapshot(tmp_path) == before


def test_atomic_dir_takes_an_empty_folder_and_unmarked_boresight_folders(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    with bio.atomic_dir(empty, "run") as tmp:
        (tmp / "metrics.json").write_text("{}")
    assert (empty / ".boresight").read_text() == "boresight run\n"
    # a run folder written before the markers existed holds only boresight's own files
    old = tmp_path / "old"
    old.mkdir()
    for name in ("metrics.json", "scenario.yaml", "timeseries.csv", "replans.json",
                 "report.html", "top_view.png"):
        (old / name).write_text("x")
    with bio.atomic_dir(old, "run") as tmp:
        (tmp / "metrics.json").write_text("{}")
    assert sorted(p.name for p in old.iterdir()) == [".boresight", "metrics.json"]
    # ... but once the user has put a file of their own into it, it is theirs
    for name in ("metrics.json", "scenario.yaml"):
        (tmp_path / "old2").mkdir(exist_ok=True)
        (tmp_path / "old2" / name).write_text("x")
    (tmp_path / "old2" / "analysis.ipynb").write_text("{}")
    with pytest.raises(bio.OutputFolderError, match="not a boresight output folder"):
        with bio.atomic_dir(tmp_path / "old2", "run"):
            pass
    assert (tmp_path / "old2" / "analysis.ipynb").exists()


def test_a_folder_that_became_foreign_during_the_block_is_left_alone(tmp_path):
    final = tmp_path / "out"
    final.mkdir()
    with pytest.raises(bio.OutputFolderError, match="not a boresight output folder"):
        with bio.atomic_dir(final, "run") as tmp:
            (tmp / "metrics.json").write_text("{}")
            (final / "notes.txt").write_text("written meanwhile")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert sorted(p.name for p in final.iterdir()) == ["notes.txt"]


# --- names -----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", [".", "..", ".hidden", "-x", "_x"])
def test_scenario_and_study_names_start_with_a_letter_or_digit(tmp_path, name):
    sc = tmp_path / "s.yaml"
    sc.write_text(f"name: '{name}'\nduration_s: 2\n")
    with pytest.raises(ScenarioError, match="name: must start with a letter or digit"):
        load_scenario(str(sc))
    with pytest.raises(ScenarioError, match="name: must start with a letter or digit"):
        load_scenario("straight", [f"name='{name}'"])
    st = tmp_path / "st.yaml"
    st.write_text(f"name: '{name}'\nbase: straight\n")
    with pytest.raises(StudyError, match="name: must start with a letter or digit"):
        load_study(str(st))
    assert load_scenario("straight", ["name=a.b-c_1"]).name == "a.b-c_1"


@pytest.mark.parametrize("name", [".", ".hidden"])
def test_run_of_a_dot_named_scenario_is_refused_and_earlier_runs_survive(tmp_path, name):
    earlier = tmp_path / "runs" / "earlier"
    earlier.mkdir(parents=True)
    (earlier / "metrics.json").write_text("{}")
    (tmp_path / "s.yaml").write_text(f"name: '{name}'\nduration_s: 2\n")
    before = snapshot(tmp_path)
    r = cli("run", "s.yaml", "--no-figures", cwd=tmp_path)
    assert r.returncode == 2
    assert "name: must start with a letter or digit" in one_error_line(r)
    assert snapshot(tmp_path) == before


# --- boresight run ---------------------------------------------------------------------------
def test_run_out_at_a_user_folder_is_refused_and_the_folder_kept(tmp_path):
    mine = user_folder(tmp_path)
    before = snapshot(tmp_path)
    r = cli("run", "straight", "--no-figures", "--set", "duration_s=2", "--out", mine)
    assert r.returncode == 2
    line = one_error_line(r)
    assert str(mine) in line and "not a boresight output folder" in line
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("where", ["afile", "afile/sub"])
def test_run_out_at_a_file_is_refused(tmp_path, where):
    (tmp_path / "afile").write_text("keep me\n")
    r = cli("run", "straight", "--no-figures", "--set", "duration_s=2", "--out",
            tmp_path / where)
    assert r.returncode == 2
    assert str(tmp_path / where) in one_error_line(r)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
    assert (tmp_path / "afile").read_text() == "keep me\n"


@pytest.mark.skipif(not bio.os.path.isdir("/proc/self"), reason="needs Linux's /proc")
def test_an_out_where_nothing_can_be_written_is_refused_before_the_run():
    """A permission bit does not tell (root may write anywhere but on /proc): the folder is
    tried before the run, one line and exit 2 instead of a failure at the end."""
    with pytest.raises(bio.OutputFolderError, match="cannot create '/proc/bsx/run': cannot "
                                                    "write in '/proc'"):
        bio.check_output_dir(bio.Path("/proc/bsx/run"), "run")
    r = cli("run", "straight", "--no-figures", "--set", "duration_s=2", "--out", "/proc/bsx")
    assert r.returncode == 2 and "cannot write in '/proc'" in one_error_line(r)


def test_run_folder_is_marked_and_a_run_does_not_replace_a_sweep(tmp_path):
    out = tmp_path / "o"
    r = cli("run", "straight", "--no-figures", "--set", "duration_s=2", "--out", out)
    assert r.returncode == 0, r.stderr
    assert (out / ".boresight").read_text() == "boresight run\n"
    sweep = tmp_path / "sw"
    sweep.mkdir()
    (sweep / ".boresight").write_text("boresight sweep\n")
    (sweep / "summary.csv").write_text("case_id\n")
    before = snapshot(sweep)
    r = cli("run", "straight", "--no-figures", "--set", "duration_s=2", "--out", sweep)
    assert r.returncode == 2
    assert "is a boresight sweep folder, not a run folder" in one_error_line(r)
    assert snapshot(sweep) == before


# --- boresight sweep -------------------------------------------------------------------------
STUDY = """\
name: tiny
base: straight
grid:
  camera.elevation_deg: [90, 200]
overrides: ["duration_s=2"]
"""


def test_sweep_refuses_a_foreign_non_empty_folder(tmp_path):
    study = tmp_path / "tiny.yaml"
    study.write_text(STUDY)
    mine = user_folder(tmp_path)
    before = snapshot(tmp_path)
    r = cli("sweep", study, "--out", mine, "--workers", "0", "--no-figures")
    assert r.returncode == 2
    line = one_error_line(r)
    assert str(mine) in line and "not a boresight sweep folder" in line
    assert snapshot(tmp_path) == before


def test_sweep_of_a_dot_named_study_is_refused(tmp_path):
    (tmp_path / "sweeps" / "earlier").mkdir(parents=True)
    study = tmp_path / "dot.yaml"
    study.write_text(STUDY.replace("name: tiny", "name: ."))
    r = cli("sweep", study, "--workers", "0", "--no-figures", cwd=tmp_path)
    assert r.returncode == 2
    assert "name: must start with a letter or digit" in one_error_line(r)
    assert sorted(p.name for p in (tmp_path / "sweeps").iterdir()) == ["earlier"]


def test_sweep_and_case_folders_are_marked_and_older_sweep_folders_resume(tmp_path):
    (tmp_path / "tiny.yaml").write_text(STUDY)
    st = load_study(str(tmp_path / "tiny.yaml"))
    out = tmp_path / "out"
    report = run_sweep(st, out, workers=0, figures=False)
    assert report.counts["ok"] == 1 and report.counts["invalid"] == 1
    assert (out / ".boresight").read_text() == "boresight sweep\n"
    cases = sorted((out / "cases").iterdir())
    assert len(cases) == 2
    assert all((c / ".boresight").read_text() == "boresight sweep-case\n" for c in cases)
    # a sweep folder of an older version: no markers anywhere
    (out / ".boresight").unlink()
    for c in cases:
        (c / ".boresight").unlink()
    (out / "notes.txt").write_text("mine")  # a sweep is resumed in place, nothing replaced
    again = run_sweep(st, out, workers=0, figures=False, retry_failed=True)
    assert again.skipped == 1 and again.ran == 1  # the invalid case, its folder replaced
    assert (out / ".boresight").read_text() == "boresight sweep\n"
    assert (out / "notes.txt").read_text() == "mine"
    marked = [c for c in cases if (c / ".boresight").exists()]
    assert len(marked) == 1
    assert json.loads((marked[0] / "result.json").read_text())["status"] == "invalid"
    # a run never replaces a sweep folder
    with pytest.raises(bio.OutputFolderError, match="boresight sweep folder"):
        with bio.atomic_dir(out, "run"):
            pass


def test_sweep_into_a_run_folder_is_refused(tmp_path):
    out = tmp_path / "r"
    with bio.atomic_dir(out, "run") as tmp:
        (tmp / "metrics.json").write_text("{}")
    (tmp_path / "tiny.yaml").write_text(STUDY)
    st = load_study(str(tmp_path / "tiny.yaml"))
    with pytest.raises(bio.OutputFolderError, match="is a boresight run folder, not a sweep"):
        run_sweep(st, out, workers=0, figures=False)
    assert sorted(p.name for p in out.iterdir()) == [".boresight", "metrics.json"]

