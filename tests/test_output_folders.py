"""Nothing deleted or overwritten that the suite did not write, and no write outside the folder
asked for: the output-folder policy every `--out` shares (orchestrator/io/outputs.py), the
scenario's name as a name, run.json's status from the first moment of a run, and a full disk."""
from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
from short_runs import tiny_toml
from f16sim.orchestrator.cli import main
from f16sim.orchestrator.io.outputs import MANIFEST, OutputFolder, OutputFolderError
from f16sim.orchestrator.scenario import schema as scenario
from f16sim.orchestrator.scenario.values import ScenarioError


@pytest.mark.parametrize("name", ["../../../../x", "runs/../x", "a/b", "a\\b", "..", ".hidden", "-rf",
                                  "", " padded", "line\nbreak", "tab\there", "x" * 101, 5])
def test_a_scenario_name_that_is_not_a_plain_name_is_refused_naming_key_and_value(name):
    with pytest.raises(ScenarioError) as raised:
        scenario.from_dict({"name": name, "duration": 1.0})
    message = str(raised.value)
    shown = repr(name) if len(repr(name)) <= 80 else repr(name)[:77] + "..."  # values.shown
    assert message.startswith(f"name = {shown}: expected a name: 1 to 100 printable characters")
    assert "\n" not in message, message


@pytest.mark.parametrize("name", ["alpha", "my scenario 2", "élévation_doublet-v1.2", "x" * 100])
def test_ordinary_names_are_names(name):
    assert scenario.from_dict({"name": name, "duration": 1.0}).name == name


# ---------------------------------------------------------------------------------------------
# Every --out: what is there and not the suite's is never replaced; a wrong kind of path is one
# line and exit 2.

TRIM = ["--airspeed", "200", "--altitude", "1000"]


def snapshot(folder: Path) -> dict[str, str]:
    """Every file under `folder` and its SHA-256: to show that nothing in it changed."""
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def refused(capsys, argv: list, *words: str) -> str:
    """main(argv) refused in one stderr line holding every word, exit 2, no traceback."""
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, (code, err)
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def test_a_run_folder_with_the_users_files_beside_a_run_of_the_same_scenario_is_refused(tmp_path, capsys):
    """A folder holding run.json of the same scenario beside the user's holiday.png and
    timeseries.mat: the suite wrote none of them (no manifest), so nothing is removed."""
    (tmp_path / "alpha.toml").write_text(tiny_toml("alpha"))
    out = tmp_path / "mine"
    out.mkdir()
    (out / "run.json").write_text(json.dumps({"scenario": {"name": "alpha"}}))
    (out / "holiday.png").write_bytes(b"\x89PNG my holiday")
    (out / "timeseries.mat").write_bytes(b"my own data")
    before = snapshot(out)
    refused(capsys, ["run", tmp_path / "alpha.toml", "--out", out, "--mode", "monolithic"],
            f"--out {out}", "not a run folder f16sim wrote", "holiday.png", "new or empty folder")
    assert snapshot(out) == before


def test_a_run_folder_the_suite_wrote_is_replaced_only_while_it_holds_nothing_else(tmp_path, capsys):
    """The suite's own run folder is replaced (its manifest lists every file); a file the user
    added, or a listed file the user changed, makes it refused, everything kept."""
    (tmp_path / "alpha.toml").write_text(tiny_toml("alpha"))
    out = tmp_path / "run"
    argv = ["run", tmp_path / "alpha.toml", "--out", out, "--mode", "monolithic", "--no-plots"]
    assert main([str(a) for a in argv]) == 0
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["kind"] == "run" and manifest["owner"] == "alpha"
    assert sorted(manifest["files"]) == ["run.json", "timeseries.csv", "timeseries.mat"]
    for name, entry in manifest["files"].items():  # size and digest of the file as it is
        assert entry == {"size": (out / name).stat().st_size,
                         "sha256": hashlib.sha256((out / name).read_bytes()).hexdigest()}
    assert main([str(a) for a in argv]) == 0  # the suite's own run: replaced
    capsys.readouterr()
    (out / "holiday.png").write_bytes(b"\x89PNG my holiday")
    before = snapshot(out)
    refused(capsys, argv, "holiday.png", "which f16sim did not write")
    assert snapshot(out) == before
    (out / "holiday.png").unlink()
    with open(out / "timeseries.csv", "a") as f:  # the user's note at the end of the data
        f.write("# checked, Tuesday\n")
    before = snapshot(out)
    refused(capsys, argv, "timeseries.csv changed since f16sim wrote it")
    assert snapshot(out) == before


@pytest.mark.parametrize("command", [
    ["linearize", *TRIM], ["trim", *TRIM], ["campaign", "monte-carlo-elevator-doublet", "--serial"],
    ["build-fmus"], ["run", "document", "--mode", "monolithic"]])
def test_a_file_given_where_a_folder_is_written_is_one_line_exit_2_and_kept(tmp_path, capsys, command):
    afile = tmp_path / "afile.txt"
    afile.write_text("my notes")
    refused(capsys, [*command, "--out", afile], f"--out {afile}: is a file, not a folder")
    assert afile.read_text() == "my notes"


@pytest.mark.parametrize("command", [
    ["linearize", *TRIM], ["trim", *TRIM], ["campaign", "monte-carlo-elevator-doublet", "--serial"],
    ["build-fmus"]])
def test_a_folder_of_other_files_is_refused_by_every_folder_out(tmp_path, capsys, command):
    thesis = tmp_path / "thesis"
    (thesis / "figures").mkdir(parents=True)
    (thesis / "thesis.tex").write_text("\\chapter{Flight}")
    (thesis / "figures" / "alpha.pdf").write_bytes(b"%PDF")
    # an FMU named as one of the suite's, not built by it: build-fmus would overwrite it
    (thesis / "Airframe.fmu").write_bytes(b"PK someone else's FMU")
    before = snapshot(thesis)
    refused(capsys, [*command, "--out", thesis], f"--out {thesis}", "f16sim did not write")
    assert snapshot(thesis) == before


def test_linearize_replaces_its_own_folder_and_refuses_a_run_folder(tmp_path, capsys):
    out = tmp_path / "lin"
    assert main(["linearize", *TRIM, "--out", str(out)]) == 0
    first = snapshot(out)
    assert main(["linearize", *TRIM, "--out", str(out)]) == 0  # its own: replaced
    assert snapshot(out).keys() == first.keys()
    capsys.readouterr()
    (tmp_path / "alpha.toml").write_text(tiny_toml("alpha"))
    run = tmp_path / "run"
    assert main(["run", str(tmp_path / "alpha.toml"), "--out", str(run), "--mode", "monolithic", "--no-plots"]) == 0
    capsys.readouterr()
    refused(capsys, ["linearize", *TRIM, "--out", run], "holds a run of scenario 'alpha' f16sim wrote")


def test_export_ssp_never_replaces_a_file_it_did_not_write_nor_writes_a_folder(tmp_path, capsys):
    from fmu_harness import built_fmu

    build_dir = built_fmu("Airframe").parent
    afile = tmp_path / "afile.txt"
    afile.write_text("my notes")
    refused(capsys, ["export-ssp", "--out", afile, "--build-dir", build_dir],
            f"--out {afile}: exists and is not an SSP archive f16sim wrote")
    assert afile.read_text() == "my notes"
    folder = tmp_path / "folder.ssp"
    folder.mkdir()
    refused(capsys, ["export-ssp", "--out", folder, "--build-dir", build_dir], "is a folder")
    ssp = tmp_path / "f16.ssp"
    for _ in range(2):  # its own archive: replaced
        assert main(["export-ssp", "--out", str(ssp), "--build-dir", str(build_dir)]) == 0
    assert not [p for p in tmp_path.iterdir() if "tmp" in p.name]  # no temporary left beside it


def test_build_fmus_takes_a_build_folder_of_the_suites_fmus_and_records_them(tmp_path, capsys):
    """FMUs built by any command's --build-dir (no manifest) are the suite's by their build record."""
    import shutil

    from fmu_harness import built_fmu

    out = tmp_path / "fmus"
    out.mkdir()
    shutil.copy(built_fmu("Actuators"), out)
    assert main(["build-fmus", "Actuators", "--out", str(out)]) == 0
    files = json.loads((out / MANIFEST).read_text())["files"]
    assert list(files) == ["Actuators.fmu"] and files["Actuators.fmu"]["size"] == (out / "Actuators.fmu").stat().st_size


def test_the_policy_refuses_what_it_cannot_know_as_its_own(tmp_path):
    """OutputFolder.claim alone: a damaged manifest, a link, a folder the manifest does not list."""
    out = tmp_path / "out"
    folder = OutputFolder.claim(out, "run", "alpha")
    folder.clear()
    folder.write_text("run.json", "{}")
    assert OutputFolder.claim(out, "run", "alpha").files.keys() == {"run.json"}
    with pytest.raises(OutputFolderError, match="holds a run of scenario 'alpha'"):
        OutputFolder.claim(out, "run", "bravo")
    (out / "link").symlink_to(tmp_path)
    with pytest.raises(OutputFolderError, match="holds link"):
        OutputFolder.claim(out, "run", "alpha")
    (out / "link").unlink()
    (out / "empty-folder").mkdir()
    with pytest.raises(OutputFolderError, match="holds empty-folder"):
        OutputFolder.claim(out, "run", "alpha")
    (out / "empty-folder").rmdir()
    (out / MANIFEST).write_text("{not json")
    with pytest.raises(OutputFolderError, match="unreadable"):
        OutputFolder.claim(out, "run", "alpha")


# ---------------------------------------------------------------------------------------------
# A full disk: a small tmpfs of our own (root), filled by the run itself.

@pytest.fixture
def small_disk(tmp_path):
    """small_disk(size) -> a new folder on a tmpfs of that size (skipped where it cannot be mounted)."""
    mounted = []

    def mount(size: str) -> Path:
        folder = tmp_path / f"disk{len(mounted)}"
        folder.mkdir()
        p = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
                           capture_output=True, text=True)
        if p.returncode != 0:
            pytest.skip(f"a small file system to fill cannot be mounted here: {p.stderr.strip() or p.returncode}")
        mounted.append(folder)
        return folder
    yield mount
    for folder in mounted:
        subprocess.run(["umount", "-l", str(folder)], capture_output=True)


def fill(folder: Path, leave: int = 0) -> None:
    """Write into `folder` until its file system is full, or until only about `leave` bytes are free."""
    with open(folder / "filler", "wb", buffering=0) as f:
        if leave:
            st = os.statvfs(folder)
            f.write(b"\0" * max(0, st.f_bavail * st.f_frsize - leave))
            return
        try:
            while True:
                f.write(b"\0" * 65536)
        except OSError:
            pass
        try:
            while True:
                f.write(b"\0")
        except OSError:
            pass


def test_a_disk_that_fills_during_the_run_keeps_the_data_written_and_run_json_says_so(small_disk, tmp_path):
    """30 s of flight at 10 ms is 4.8 MB of CSV; the disk has room for the run when it starts (the
    size check before the run passes) and is filled by someone else to 2 MiB free once run.json
    says "running". One line naming the file and the space, exit 1; run.json (written first,
    "running") says "failed" with that reason; the CSV keeps every whole row written, the folder
    stays the suite's."""
    (tmp_path / "long.toml").write_text("name = \"long\"\nduration = 30.0\nbase_commands = \"document\"\n"
                                        "[recording]\ndecimation = 10\n")
    disk = small_disk("32m")
    out = disk / "run"
    run = subprocess.Popen([sys.executable, "-m", "f16sim.orchestrator.cli", "run", str(tmp_path / "long.toml"),
                            "--out", str(out), "--mode", "monolithic"], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (out / "run.json").is_file() and run.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    fill(disk, leave=2 << 20)  # the data is written after the flight, which has only begun
    _, stderr = run.communicate(timeout=300)
    p = subprocess.CompletedProcess(run.args, run.returncode, "", stderr)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 1 and len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    assert lines[0].startswith(f"f16sim run: disk full writing {out}/timeseries.")
    assert "written" in lines[0] and "free on its file system" in lines[0]
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "failed" and record["reason"].startswith("disk full writing") and record["plots"] == []
    assert record["stop_reason"] == "completed" and record["stop_time_s"] == 30.0  # the flight itself
    text = (out / "timeseries.csv").read_bytes().decode()
    header, units, *rows = text.split("\r\n")[:-1]  # the last piece: a row cut by the full disk
    assert header.startswith("time,") and units.startswith("s,") and len(rows) > 100
    times = [float(row.split(",")[0]) for row in rows]
    assert times == pytest.approx([0.01 * k for k in range(len(rows))], abs=1e-9)
    OutputFolder.claim(out, "run", "long")  # still the suite's folder: a later run may replace it


def test_a_campaign_whose_disk_fills_keeps_its_rows_and_says_failed(small_disk):
    """The disk filled after the first run: the table in run order cannot be written at the end.
    DiskFull names metrics.csv; the journal (metrics.csv, completion order) keeps every run, whole;
    campaign.json says "failed" and why."""
    from test_campaign import CAMPAIGN

    from fmu_harness import built_fmu
    from f16sim.orchestrator import campaign
    from f16sim.orchestrator.io.outputs import DiskFull

    build_dir = built_fmu("Airframe").parent
    for model in ("Actuators", "Environment", "Sensors"):
        built_fmu(model)
    disk = small_disk("16m")  # room for the campaign when it starts (its size check passes)
    out = disk / "campaign"

    def progress(done, failed, total):
        if done == 1:
            fill(disk)
    with pytest.raises(DiskFull, match=f"disk full writing {out}/metrics.csv: .* free on its file system"):
        campaign.run_campaign(tomllib.loads(CAMPAIGN), serial=True, out=out, build_dir=build_dir, plots=False,
                              progress=progress)
    info = json.loads((out / "campaign.json").read_text())
    assert info["state"] == "failed" and "disk full writing" in info["reason"] and info["totals"]["done"] == 4
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a torn row would warn
        rows = campaign.read_metrics(out)
    assert sorted(r["run"] for r in rows) == [0, 1, 2, 3]


def test_a_metrics_row_that_does_not_fit_is_taken_back_whole(small_disk):
    """Rows appended to a full disk until one does not fit in the journal's last block: DiskFull,
    and the journal ends with the last whole row (the reader finds no torn row)."""
    from test_campaign import CAMPAIGN

    from f16sim.orchestrator.campaign.store import CampaignWriter, read_metrics
    from f16sim.orchestrator.io.outputs import DiskFull

    spec = scenario.from_dict(tomllib.loads(CAMPAIGN)).campaign
    disk = small_disk("1m")
    writer = CampaignWriter(OutputFolder.claim(disk / "campaign", "campaign", "tiny-campaign"), spec,
                            np.linspace(0.0, 1.0, 101), "csv", {})
    fill(disk)
    added = 0
    with pytest.raises(DiskFull, match="metrics.csv"):
        for run in range(spec.runs * 100):
            writer.add({"run": run, "status": "failed", "drawn": {k: 1.0 for k in spec.drawn},
                        "metrics": {}, "stop_time_s": 0.0, "wall_time_s": 0.0, "worker": "",
                        "stop_reason": "failed", "error": "x" * 700, "signals": None})
            added += 1
    assert 0 < added < spec.runs * 100
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a torn row would warn
        assert [r["run"] for r in read_metrics(disk / "campaign")] == list(range(added))


def test_a_damaged_metrics_table_reads_back_in_one_clear_line(tmp_path):
    """A torn last row (a process killed while appending it) is left out with a warning; a
    damaged row inside the table is a CampaignFolderError naming the file and row, not TypeError."""
    from f16sim.orchestrator.campaign.store import CampaignFolderError, read_metrics

    header = "run,status,Airframe.mass,stop_time_s,wall_time_s,worker,stop_reason,error\r\n"
    good = "0,completed,9000.5,1.0,0.5,w,completed,\r\n"
    (tmp_path / "metrics.csv").write_text(header + good + "1,compl", newline="")
    with pytest.warns(RuntimeWarning, match="last row is torn"):
        rows = read_metrics(tmp_path)
    assert [r["run"] for r in rows] == [0] and rows[0]["Airframe.mass"] == 9000.5
    (tmp_path / "metrics.csv").write_text(header + "1,compl\r\n" + good, newline="")
    with pytest.raises(CampaignFolderError, match=r"metrics.csv: row 2: 2 values, expected 8"):
        read_metrics(tmp_path)
    (tmp_path / "metrics.csv").write_text(header + good.replace("9000.5", "heavy") + good, newline="")
    with pytest.raises(CampaignFolderError, match=r"row 2: 'heavy' is not a number"):
        read_metrics(tmp_path)


def test_plot_never_replaces_a_png_the_suite_did_not_write(tmp_path, capsys):
    """`f16sim plot` draws aside and moves each plot in: the user's own states.png in the run
    folder is kept and the command says so; without it, the plots land and are recorded."""
    (tmp_path / "alpha.toml").write_text(tiny_toml("alpha"))
    out = tmp_path / "run"
    assert main(["run", str(tmp_path / "alpha.toml"), "--out", str(out), "--mode", "monolithic", "--no-plots"]) == 0
    capsys.readouterr()
    (out / "states.png").write_bytes(b"\x89PNG my own sketch of the states")
    before = snapshot(out)
    refused(capsys, ["plot", out], f"{out}/states.png: exists and f16sim did not write it")
    assert snapshot(out) == before
    (out / "states.png").unlink()
    assert main(["plot", str(out)]) == 0
    drawn = sorted(p.name for p in out.glob("*.png"))
    assert "states.png" in drawn and not list(out.glob(".*tmp"))
    listed = json.loads((out / MANIFEST).read_text())["files"]
    assert set(drawn) <= listed.keys()
    assert main(["run", str(tmp_path / "alpha.toml"), "--out", str(out), "--mode", "monolithic", "--no-plots"]) == 0
    assert not list(out.glob("*.png"))  # the plots are the suite's: replaced with the run
