"""The bench command line, run as a user would."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from racebench.harness.cli import main
from racebench.harness.plugins import load_registry
from tests.conftest import VEHICLES


def bench(*args, cwd=None):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_list_shows_builtins_and_the_example_plugin():
    out = bench("list").output
    for name in ("cl", "gt", "tum-raceline", "qss", "builtin:roboracer-l", "f1", "roboracer", "shortest", "f1-lowdrag"):
        assert name in out, name
    assert "tum:Monza" in bench("list", "tracks").output
    sources = bench("list", "telemetry_sources").output
    for name in ("f1-race", "tracinginsights", "fastf1", "csv"):
        assert name in sources, name


def test_console_script_is_installed():
    proc = subprocess.run([sys.executable, "-m", "racebench.harness.cli", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "bench run --init all --track all" in proc.stdout


def test_run_all_on_builtin_tracks_and_resume(tmp_path):
    res = bench("run", "--init", "all", "--track", "builtin:roboracer-l,builtin:hairpin", "--out", str(tmp_path),
                "--name", "x")
    assert res.exit_code == 0, res.output
    assert "summary" in res.output and "ok" in res.output
    table = pd.read_parquet(tmp_path / "x" / "results.parquet")
    assert set(table.initializer) >= {"cl", "gt", "shortest"}
    assert (table[table.initializer == "cl"].status == "ok").all()
    assert (table[table.initializer == "gt"].status == "skipped").all()
    again = bench("run", "--init", "all", "--track", "builtin:roboracer-l,builtin:hairpin", "--out", str(tmp_path),
                  "--name", "x")
    assert again.exit_code == 2 and "already holds" in again.output
    resumed = bench("run", "--init", "all", "--track", "builtin:roboracer-l,builtin:hairpin", "--out", str(tmp_path),
                    "--resume")
    assert resumed.exit_code == 0 and "resumed" in resumed.output


def test_example_plugin_runs_through_bench(tmp_path):
    res = bench("run", "--init", "shortest", "--track", "builtin:hairpin", "--vehicle", "f1-lowdrag",
                "--out", str(tmp_path), "--name", "s")
    assert res.exit_code == 0, res.output
    row = pd.read_parquet(tmp_path / "s" / "results.parquet").iloc[0]
    assert (row.initializer, row.vehicle, row.status) == ("shortest", "f1-lowdrag", "ok")


def test_bad_input_is_one_line(tmp_path):
    res = CliRunner().invoke(main, ["run", "--track", "Atlantis", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "error: unknown track 'Atlantis'" in res.output
    assert "Traceback" not in res.output
    car = tmp_path / "car.toml"
    car.write_text("name = 'car'\n")
    res = CliRunner().invoke(main, ["run", "--vehicle", str(car), "--track", "builtin:hairpin", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "car.toml: missing table [chassis]" in res.output
    res = CliRunner().invoke(main, ["run", "-o", "novalue", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "key=value" in res.output


def test_show_track_writes_png(tmp_path):
    out = tmp_path / "monza.png"
    res = bench("show", "track", "tum:Monza", "--out", str(out))
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "tum-raceline" in res.output


def test_tracks_fetch_from_local_archive(tum_archive, tmp_path):
    archive = tum_archive(tmp_path / "db.zip", tracks=("Monza",))
    res = bench("tracks", "fetch", "tum", "--source", str(archive), "--dest", str(tmp_path / "db"))
    assert res.exit_code == 0 and "1 tracks" in res.output
    assert (tmp_path / "db" / "tracks" / "Monza.csv").is_file()


def test_report_prints_statistics_and_writes_plots(tmp_path):
    res = bench("run", "--init", "cl,shortest", "--track", "builtin:hairpin,builtin:chicane,builtin:sweepers",
                "--out", str(tmp_path), "--name", "rep")
    assert res.exit_code == 0, res.output
    rep = bench("report", str(tmp_path / "rep"))
    assert rep.exit_code == 0, rep.output
    assert "mean ± std" in rep.output and "paired against 'cl'" in rep.output
    assert "theirs" not in rep.output  # the study's numbers are mintime's, not qss's
    folder = tmp_path / "rep" / "report"
    assert (folder / "report.md").is_file() and (folder / "tables.tex").is_file()
    pngs = sorted(p.name for p in (folder / "plots").glob("*.png"))
    assert {"speed-builtin-chicane-qss-f1.png", "speed-builtin-hairpin-qss-f1.png",
            "speed-builtin-sweepers-qss-f1.png"} <= set(pngs), pngs
    other = bench("report", str(tmp_path / "rep"), "--out", str(tmp_path / "elsewhere"), "--no-plots")
    assert other.exit_code == 0 and (tmp_path / "elsewhere" / "report.md").is_file()
    assert not (tmp_path / "elsewhere" / "plots").exists()


def test_a_crossover_notice_prints_once_per_run_and_not_in_report(tmp_path):
    """Told by the plan from the track's crossovers: once in every run (the second run in this
    process finds the track loaded already), never by the runs' own loads or by the report."""
    for name in ("a", "b"):
        res = bench("run", "--init", "cl", "--track", "builtin:figure-eight", "--out", str(tmp_path), "--name", name)
        assert res.exit_code == 0, res.output
        assert [line for line in res.output.splitlines() if line.startswith("notice:")] == [
            "notice: racebench builtin curve 'figure-eight': crossover at (0.0, 0.0) m: s = 486.0 m passes "
            "s = 1199.1 m at 53° (a grade-separated crossover: accepted)"]
    rep = bench("report", str(tmp_path / "a"), "--no-plots")  # Table I still loads the track for a gt line
    assert rep.exit_code == 0 and "notice:" not in rep.output


def run_json(tmp_path, name):
    return pd.read_parquet(tmp_path / name / "results.parquet")


def test_bad_options_fail_before_the_first_run_with_one_line(tmp_path):
    for opt, words in [("mintime.max_iter=abc", "option mintime.max_iter='abc': must be a whole number"),
                       ("mincurv.nosuch=1", "option 'mincurv.nosuch': no plugin of this run takes it"),
                       ("max_itr=5", "option 'max_itr': no plugin of this run takes it")]:
        res = CliRunner().invoke(main, ["run", "--solver", "qss,mintime", "--init", "cl", "--track", "builtin:hairpin",
                                        "-o", opt, "--out", str(tmp_path), "--name", "o"])
        assert res.exit_code == 2 and words in res.output, res.output
        assert len(res.output.strip().splitlines()) == 1 and not (tmp_path / "o").exists()
    res = CliRunner().invoke(main, ["run", "--solver", "mincurv", "--init", "cl", "--track", "builtin:hairpin",
                                    "-o", "mincurv.nosuch=1", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "unknown option 'mincurv.nosuch'" in res.output


def test_an_option_of_one_solver_leaves_the_other_solvers_keys_alone():
    from racebench.harness.planning import TrackResolver, plan_runs

    reg = load_registry()

    def keys(**options):
        plan = plan_runs(reg, TrackResolver(reg), tracks="builtin:hairpin", initializers="cl",
                         solvers="qss,mintime", options=options)
        return {s.solver: s.key for s in plan.specs}

    plain, capped = keys(), keys(**{"mintime.max_iter": "50"})
    assert plain["qss"] == capped["qss"] and plain["mintime"] != capped["mintime"]
    assert keys(max_iter="50") == capped  # a plain key goes to the plugins that declare it


def test_options_are_listed():
    out = bench("options", "mintime").output
    assert "max_iter" in out and "ipopt.*" in out and "IPOPT iteration cap" in out
    assert "nlp_solver" in out and "ipopt | fatrop" in out and "fatrop.*" in out
    assert "smooth_m2" in bench("list", "initializers", "--options").output
    assert "cl takes no options" in bench("options", "cl").output


def test_options_lists_the_profiles_with_what_they_set():
    out = bench("options", "mintime").output
    assert "mintime profiles (-o mintime.profile=NAME" in out
    assert "reference" in out and "path_points=end" in out and "scaling=tum" in out


def test_inputs_are_checked_up_front(tmp_path, shared_data):
    cases = [
        (["--step", "0"], "--step must be > 0"),
        (["--step", "-1"], "--step must be > 0"),
        (["--step", "1000", "--track", "builtin:hairpin"], "--step 1000: too coarse for track builtin:hairpin"),
        (["--track", str(tmp_path / "missing.csv")], "missing.csv"),
        (["--track", "tum:Monzza"], "did you mean tum:Monza?"),
        (["--init", "cll"], "did you mean cl?"),
    ]
    for args, words in cases:
        res = CliRunner().invoke(main, ["run", *args, "--out", str(tmp_path), "--name", "u"])
        assert res.exit_code == 2 and words in res.output, (args, res.output)
        assert len(res.output.strip().splitlines()) == 1 and "Traceback" not in res.output
    res = bench("run", "--init", "cl,cl", "--track", "tum:monza", "--out", str(tmp_path), "--name", "case")
    assert res.exit_code == 0 and "each name runs once" in res.output, res.output
    table = run_json(tmp_path, "case")
    assert table.track.tolist() == ["tum:Monza"] and table.initializer.tolist() == ["cl"]


def test_bad_vehicle_files_are_one_line(tmp_path):
    garbage = tmp_path / "garbage.toml"
    garbage.write_bytes(bytes(range(256)))
    folder = tmp_path / "x.toml"
    folder.mkdir()
    for path, words in [(garbage, "garbage.toml: not a text file"), (folder, "x.toml: is a directory")]:
        res = CliRunner().invoke(main, ["run", "--vehicle", str(path), "--track", "builtin:hairpin",
                                        "--out", str(tmp_path)])
        assert res.exit_code == 2 and words in res.output and "Traceback" not in res.output, res.output


def test_exit_code_is_1_when_a_run_fails(tmp_path):
    res = bench("run", "--init", "cl", "--solver", "qss,mintime", "--track", "builtin:hairpin", "-o", "max_iter=1",
                "-o", "mintime.step_m=25", "-o", "verify=false", "--out", str(tmp_path), "--name", "f")
    assert res.exit_code == 1, res.output
    table = run_json(tmp_path, "f").set_index("solver")
    assert table.status.to_dict() == {"qss": "ok", "mintime": "failed"}
    assert "Maximum_Iterations_Exceeded" in table.solver_status["mintime"]


def test_resume_finishes_the_stored_plan_and_refuses_another(tmp_path):
    res = bench("run", "--init", "cl", "--track", "builtin:hairpin,builtin:chicane", "--out", str(tmp_path),
                "--name", "p")
    assert res.exit_code == 0
    (tmp_path / "p" / "runs" / sorted(p.name for p in (tmp_path / "p" / "runs").iterdir())[0]).unlink()
    again = bench("run", "--resume", "--out", str(tmp_path))  # the latest folder, its own plan
    assert again.exit_code == 0 and "1 ok, 1 resumed" in again.output, again.output
    assert len(run_json(tmp_path, "p")) == 2
    other = CliRunner().invoke(main, ["run", "--resume", "--out", str(tmp_path), "--init", "mc"])
    assert other.exit_code == 2 and "holds the plan initializers='cl'" in other.output.replace("inits", "initializers")


def test_report_on_a_run_without_ok_rows(tmp_path):
    res = bench("run", "--init", "gt", "--track", "builtin:hairpin", "--out", str(tmp_path), "--name", "s")
    assert res.exit_code == 0 and "1 skipped" in res.output
    rep = bench("report", str(tmp_path / "s"))
    assert rep.exit_code == 0 and "1 skipped; no ok runs, so nothing to compare" in rep.output


def test_rows_record_the_grid_actually_used_and_repeats_skip_once(tmp_path):
    res = bench("run", "--init", "cl,gt", "--track", "builtin:roboracer-l", "--repeat", "2", "--out", str(tmp_path),
                "--name", "g")
    assert res.exit_code == 0 and "rep" in res.output
    table = run_json(tmp_path, "g")
    ok = table[table.status == "ok"]
    assert sorted(ok.repetition) == [0, 1] and np.allclose(ok.step_m, 0.1, rtol=1e-3) and (ok.step_requested_m == 2.0).all()
    assert (table.status == "skipped").sum() == 1  # gt declined once, not per repetition
    assert (tmp_path / "g" / ok.seed_file.iloc[0]).is_file()


def test_ctrl_c_exits_130_and_says_how_to_continue(tmp_path):
    import signal
    import time

    # 26 tracks × 10 repetitions: long enough that the interrupt comes mid-batch. A process started
    # in the background of a shell inherits SIGINT ignored (and Python then never raises
    # KeyboardInterrupt): give the child the default disposition, as a terminal would.
    proc = subprocess.Popen([sys.executable, "-m", "racebench.harness.cli", "run", "--init", "cl", "--track", "all",
                             "--repeat", "10", "--out", str(tmp_path), "--name", "i"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    runs = tmp_path / "i" / "runs"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (runs.is_dir() and any(runs.glob("*.json"))):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, out
    assert "continue with: bench run --resume" in out and "--name i" in out
    done = len(list(runs.glob("*.json")))
    assert 0 < done < 26 * 10 and len(pd.read_parquet(tmp_path / "i" / "results.parquet")) == done


def test_gt_lines_are_built_on_first_use(tmp_path):
    """A fresh cache: 'bench run --init gt' builds the expert line it needs, once, and runs it."""
    res = bench("run", "--init", "gt", "--track", "tum:Spielberg", "--out", str(tmp_path), "--name", "gt")
    assert res.exit_code == 0, res.output
    assert "notice: building the expert lines (gt) of 1 circuits" in res.output
    assert "done 1/1: gt Spielberg (" in res.output  # no terminal: a line per built line
    assert run_json(tmp_path, "gt").status.tolist() == ["ok"]
    again = bench("run", "--init", "gt", "--track", "tum:Spielberg", "--out", str(tmp_path), "--name", "gt2")
    assert again.exit_code == 0 and "notice" not in again.output


def test_a_preset_fills_only_what_is_not_given(tmp_path):
    import json

    res = bench("run", "--preset", "study", "--track", "builtin:hairpin", "--init", "cl", "--solver", "qss",
                "--workers", "1", "--out", str(tmp_path), "--name", "p")
    assert res.exit_code == 0, res.output
    command = json.loads((tmp_path / "p" / "plan.json").read_text())["command"]
    assert (command["tracks"], command["inits"], command["solvers"]) == ("builtin:hairpin", "cl", "qss")
    assert command["vehicles"] == "f1"  # from the preset
    assert command["options"] == {}  # the preset's seed modes and mintime step: qss has neither


def test_without_a_terminal_each_finished_run_is_one_line(tmp_path):
    """CliRunner's stdout is no terminal (a log, CI): a plain line per run, not a bar at the end."""
    res = bench("run", "--init", "cl,mc", "--track", "builtin:hairpin", "--out", str(tmp_path), "--name", "log")
    assert res.exit_code == 0, res.output
    lines = [line for line in res.output.splitlines() if line.startswith("done ")]
    assert [line.split(" (")[0] for line in lines] == ["done 1/2: builtin:hairpin · cl → qss: ok",
                                                        "done 2/2: builtin:hairpin · mc → qss: ok"]
    assert all(line.endswith(" s)") for line in lines) and "2/2 0:0" not in res.output  # no bar


def ring_csv(path, radius_m=120.0, half_width_m=6.0, n=400):
    """A ring track file (TUM format): 754 m, the smallest full-size problem for mintime."""
    phi = np.arange(n) * 2 * np.pi / n
    rows = [f"{radius_m * np.cos(p):.4f},{radius_m * np.sin(p):.4f},{half_width_m},{half_width_m}" for p in phi]
    path.write_text("# x_m,y_m,w_tr_right_m,w_tr_left_m\n" + "\n".join(rows) + "\n")
    return path


def test_step_is_the_solvers_grid_unless_its_own_option_says_otherwise(tmp_path, monkeypatch):
    """Issue 22: --step 6 collocates mintime on 6 m (not its own 3 m); -o mintime.step_m=12 wins."""
    monkeypatch.chdir(tmp_path)  # a short track name: the summary table keeps every column
    ring_csv(tmp_path / "ring.csv")
    common = ["run", "--init", "cl", "--solver", "mintime", "--track", "ring.csv",
              "--vehicle", "f1", "--step", "6", "-o", "mintime.max_iter=1", "-o", "mintime.verify=false",
              "--out", str(tmp_path)]
    follows = bench(*common, "--name", "follows")
    own = bench(*common, "-o", "mintime.step_m=12", "--name", "own")
    a, b = run_json(tmp_path, "follows").iloc[0], run_json(tmp_path, "own").iloc[0]
    assert a.step_m == pytest.approx(2 * np.pi * 120 / 126) and a.metric_step_m == pytest.approx(a.step_m)
    assert json.loads(a.solver_options)["step_m"] == 6.0  # in the run key, as -o mintime.step_m=6 would be
    assert b.step_m == a.step_m and b.metric_step_m == pytest.approx(2 * np.pi * 120 / 63)
    assert "5.98 │" in follows.output and "5.98→12" in own.output  # the summary's grid column: seed→solver


def test_the_study_presets_grid_stays_and_a_given_step_overrides_it(tmp_path):
    """The study's 6 m mintime grid is unchanged; --step given as well is the run's grid (no solve:
    gt declines a track without an expert line, so only the plan is written)."""
    ring = ring_csv(tmp_path / "ring.csv")

    def options(*extra, name):
        res = bench("run", "--preset", "study", "--init", "gt", "--track", str(ring), "--workers", "1", *extra,
                    "--out", str(tmp_path), "--name", name)
        assert res.exit_code == 0, res.output
        return json.loads((tmp_path / name / "plan.json").read_text())["command"]["options"]

    assert options(name="study")["mintime.step_m"] == "6"
    assert options("--step", "3", name="step3")["mintime.step_m"] == "3.0"


def test_verbose_shows_ipopt_iterations_and_a_resume_may_add_them(tmp_path):
    """--verbose (and -o mintime.progress=N) only show: the run key, the row's options and the
    stored plan stay as without, so a resume may add or drop them."""
    args = ["run", "--init", "cl", "--solver", "mintime", "--track", str(ring_csv(tmp_path / "ring.csv")),
            "--vehicle", "f1", "-o", "mintime.step_m=12", "-o", "mintime.max_iter=1", "-o", "mintime.verify=false",
            "--out", str(tmp_path)]
    quiet, verbose = bench(*args, "--name", "quiet"), bench(*args, "--verbose", "--name", "verbose")
    assert "IPOPT iteration" not in quiet.output
    assert "mintime csv:ring: IPOPT iteration 0: objective " in verbose.output  # a line every 10 iterations
    assert "IPOPT iteration 1:" not in verbose.output
    plans = [json.loads((tmp_path / n / "plan.json").read_text()) for n in ("quiet", "verbose")]
    assert plans[0] == plans[1]
    rows = [run_json(tmp_path, n).iloc[0] for n in ("quiet", "verbose")]
    assert rows[0].run_key == rows[1].run_key and rows[0].options == rows[1].options
    resumed = bench("run", "--resume", "--out", str(tmp_path), "--name", "quiet", "-o", "mintime.progress=1")
    assert resumed.exit_code == 1 and "IPOPT iteration 1:" in resumed.output  # the failed run, retried, shown


def one_error_line(res, words):
    assert res.exit_code == 2 and words in res.output, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "\x1b" not in res.output, res.output


def test_run_names_are_one_safe_folder_and_never_leave_out(tmp_path):
    out = tmp_path / "out"
    for name, words in [("x" * 300, "300 characters exceed the limit of 100"), ("/" * 3000, "3000 characters"),
                        ("../../../escaped", "a run name is one folder name"), (str(tmp_path / "abs"), "one folder"),
                        (".", "not starting with '.'"), ("..", "not starting with '.'"),
                        ("red\x1b[31m", "'red\\x1b[31m'")]:
        one_error_line(bench("run", "--track", "builtin:hairpin", "--out", str(out), "--name", name), words)
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # nothing written, inside --out or out of it


def test_resume_with_nothing_to_resume_names_the_folder(tmp_path):
    one_error_line(bench("run", "--resume", "--out", str(tmp_path)), f"--resume: {tmp_path} holds no run to resume")
    one_error_line(bench("run", "--resume", "--out", str(tmp_path), "--name", "nothere"),
                   f"--resume: {tmp_path / 'nothere'} holds no run to resume")
    assert not (tmp_path / "nothere" / "runs").exists()


def test_limits_of_the_run_command_are_one_line(tmp_path):
    one_error_line(bench("run", "--repeat", "10000000", "--out", str(tmp_path)),
                   "--repeat: 10,000,000 exceeds the limit of 1,000 (racebench.limits.MAX_REPEAT)")
    one_error_line(bench("run", "--track", "builtin:hairpin", "--step", "0.0001", "--out", str(tmp_path)),
                   "grid points on 2172 m, beyond the limit of 250,000 (racebench.limits.MAX_GRID_POINTS)")
    one_error_line(bench("run", "--track", "builtin:hairpin", "--vehicle", "/dev/zero", "--out", str(tmp_path)),
                   "/dev/zero: not a regular file")
    one_error_line(bench("run", "--init", "all", "--solver", "all", "--repeat", "1000", "--out", str(tmp_path)),
                   "exceeds the limit of 100,000 (racebench.limits.MAX_RUNS)")


def test_control_characters_of_an_input_are_shown_escaped_in_its_error(tmp_path):
    one_error_line(bench("run", "--track", "\x1b[2J\x1b[31mMonza\nfake", "--out", str(tmp_path)),
                   "unknown track '\\x1b[2J\\x1b[31mMonza\\x0afake'")


def test_a_scheduler_address_is_checked_before_anything_starts(tmp_path):
    for address in ("garbage", "tcp://host", "tcp://host:99999", "http://host:8786", "tcp://a b:1"):
        one_error_line(bench("run", "--executor", "dask", "--scheduler", address, "--out", str(tmp_path)),
                       f"--scheduler {address!r}: expected tcp://HOST:PORT")


def test_an_infinite_lap_is_a_failed_run_with_the_reason(tmp_path):
    car = tmp_path / "heavy.toml"
    text = (VEHICLES / "f1.toml").read_text()
    car.write_text('allow_outside_range = ["chassis.mass_kg"]\n' + text.replace("mass_kg = 800.0", "mass_kg = 1e308", 1))
    res = bench("run", "--init", "cl", "--track", "builtin:hairpin", "--vehicle", str(car),
                "--out", str(tmp_path), "--name", "inf")
    assert res.exit_code == 1, res.output
    row = run_json(tmp_path, "inf").iloc[0]
    assert row.status == "failed" and "lap time is inf" in row.message
