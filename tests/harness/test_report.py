"""``bench report`` from a small stored run (tests/data/report-run: 2 TUM tracks × cl, mc, gt, f1nn ×
mintime in both seed modes, made by the real harness, see its README) and from hand-made rows."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from racebench.harness.cli import main
from racebench.harness.report import build_report, pack, write_report
from racebench.harness.results import ResultStore

RUN = Path(__file__).resolve().parents[1] / "data" / "report-run"


def stored_rows() -> pd.DataFrame:
    return pd.DataFrame([json.loads(p.read_text()) for p in sorted((RUN / "runs").glob("*.json"))])


def seed_mode(options: str) -> str:
    return json.loads(options).get("seed", "geometry")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    rep = build_report(RUN, tmp_path_factory.mktemp("rep") / "report")
    write_report(rep)
    return rep


def test_the_stored_run_is_small_and_holds_a_real_failure():
    rows = stored_rows()
    assert len(rows) == 16 and set(rows.status) == {"ok", "failed"}
    assert {seed_mode(o) for o in rows.solver_options} == {"geometry", "full"}
    # the mc seed on Spielberg hit the 60 s cap in the geometry mode (a fragile solve)
    failed = rows[rows.status == "failed"]
    assert ("tum:Spielberg", "mc", "geometry") in set(zip(failed.track, failed.initializer,
                                                          failed.solver_options.map(seed_mode)))
    assert sum(p.stat().st_size for p in RUN.rglob("*") if p.is_file()) < 2_000_000


def test_table_ii_has_one_row_per_initializer_and_seed_mode_from_the_rows(report):
    rows = stored_rows().assign(mode=lambda f: f.solver_options.map(seed_mode))
    t2 = report.table2.set_index(["seed_mode", "initializer"])
    assert sorted(t2.index) == sorted((m, i) for m in ("full", "geometry") for i in ("cl", "f1nn", "gt", "mc"))
    for (mode, init), block in rows.groupby(["mode", "initializer"]):
        r = t2.loc[(mode, init)]
        ok = block[(block.status == "ok") & (block.solver_status == "Solve_Succeeded")]
        assert (r.planned, r.ok, r.failed) == (len(block), len(ok), len(block) - len(ok))
        assert r.success_rate == pytest.approx(len(ok) / len(block))
        assert r.iterations_mean == pytest.approx(ok.iterations.mean())
        assert r.iterations_std == pytest.approx(ok.iterations.std(ddof=1), nan_ok=True)
        assert r.iterations_max == ok.iterations.max()
        total = ok.init_time_s + ok.solve_time_s
        assert r.total_time_s_mean == pytest.approx(total.mean()) and r.total_time_s_max == pytest.approx(total.max())
        assert r.init_time_s_mean == pytest.approx(ok.init_time_s.mean())
        assert r.lap_time_s_mean == pytest.approx(ok.lap_time_s.mean())
    mc = t2.loc[("geometry", "mc")]
    assert (mc.planned, mc.ok, mc.success_rate) == (2, 1, 0.5)  # the failed solve counts against mc
    cl_geo = rows[(rows.initializer == "cl") & (rows["mode"] == "geometry")].iterations.mean()
    f1nn_full = rows[(rows.initializer == "f1nn") & (rows["mode"] == "full")].iterations.mean()
    assert t2.loc[("full", "f1nn"), "rel_iterations_vs_cl_geometry"] == pytest.approx(f1nn_full / cl_geo - 1)
    # two tracks: the exact Wilcoxon p is at least 0.5, so no marker may appear
    assert not t2.filter(like="sig_").to_numpy().any()


def test_table_i_scores_each_seed_line_against_the_gt_seed_line(report):
    rows = stored_rows().sort_values("run_key")
    errors = report.errors.set_index(["track", "initializer"])
    assert sorted(errors.index) == sorted((t, i) for t in ("tum:Sakhir", "tum:Spielberg") for i in ("cl", "f1nn", "mc"))
    for track, block in rows.groupby("track"):
        gt = pd.read_parquet(RUN / block[block.initializer == "gt"].seed_file.iloc[0])
        cl = pd.read_parquet(RUN / block[block.initializer == "cl"].seed_file.iloc[0])
        assert errors.loc[(track, "cl"), "rmse_m"] == pytest.approx(np.sqrt(np.mean((cl.d_m - gt.d_m) ** 2)))
        assert errors.loc[(track, "cl"), "mae_m"] == pytest.approx(np.mean(np.abs(cl.d_m - gt.d_m)))
        assert "fold" in errors.loc[(track, "f1nn"), "seed_checkpoint"] and errors.loc[(track, "f1nn"), "seed_fold"] != ""
    t1 = report.table1.set_index("initializer")
    assert t1.loc["cl", "rmse_m_mean"] == pytest.approx(errors.xs("cl", level="initializer").rmse_m.mean())


def test_markdown_and_latex_hold_the_tables_and_the_study_labelled_as_theirs(report):
    md, tex = report.markdown, report.latex
    t2 = report.table2.set_index(["seed_mode", "initializer"])
    cl = t2.loc[("geometry", "cl")]
    assert f"| geometry | CL | 2/2 (100 %) | {cl.iterations_mean:.1f} ± {cl.iterations_std:.1f} |" in md
    assert "| geometry | MC | 1/2 (50 %) |" in md
    assert "## Table II" in md and "## Table I" in md and "### Per track" in md
    assert "theirs (study, published)" in md and "521.6 ± 149" in md and "| F1-NN | 434.5 ± 103.1 | 123.4 | 0.63 |" in md
    assert "† vs CL, ‡ vs MC" in md and "residual-fold" in md
    for word in (r"\toprule", r"\midrule", r"\bottomrule", r"\label{tab:seeds}", r"\label{tab:seed-errors}",
                 r"$\pm$", r"\begin{tabular}"):
        assert word in tex
    assert (report.out / "report.md").read_text() == md and (report.out / "tables.tex").read_text() == tex
    assert "2026-" in md  # the run's own dates, from the rows


def test_the_figures_exist_and_are_linked(report):
    names = {p.name for p in report.plots}
    for track in ("tum-Sakhir", "tum-Spielberg"):
        assert f"convergence-{track}-mintime-f1.png" in names and f"speed-{track}-mintime-f1.png" in names
        assert {f"lines-{track}-mintime-f1-geometry.png", f"lines-{track}-mintime-f1-full.png"} <= names
    assert {"box-iterations-mintime.png", "box-total-time-mintime.png"} <= names
    for p in report.plots:
        assert p.parent == report.out / "plots" and p.read_bytes()[:4] == b"\x89PNG"
        assert f"](plots/{p.name})" in report.markdown


def test_the_report_is_deterministic(report, tmp_path):
    first = build_report(RUN, tmp_path / "a", plots=False)
    second = build_report(RUN, tmp_path / "b", plots=False)
    assert first.markdown == second.markdown and first.latex == second.latex == report.latex
    assert report.markdown.startswith(first.markdown)  # the figures only add their section
    for rep in (first, second):
        write_report(rep)
    for name in ("report.md", "tables.tex", "table1.csv", "table2.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_a_packed_run_gives_the_same_tables(tmp_path):
    """What gets committed beside a report is the packed copy: it must give the same report."""
    size = pack(RUN, tmp_path / "report-run")
    assert 0 < size < sum(f.stat().st_size for f in RUN.rglob("*") if f.is_file())
    assert not list((tmp_path / "report-run" / "lines").glob("*.csv"))
    first = build_report(RUN, tmp_path / "a", plots=False)
    again = build_report(tmp_path / "report-run", tmp_path / "b", plots=False)
    assert first.markdown == again.markdown and first.latex == again.latex


def test_a_failed_solve_counts_against_its_initializer(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(RUN, run)
    rows = stored_rows().sort_values("run_key")
    cl_geo = rows[(rows.initializer == "cl") & rows.solver_options.str.contains('"geometry"')]
    victim = cl_geo.iloc[0]
    path = run / "runs" / f"{victim.run_key}.json"
    row = json.loads(path.read_text())
    row.update(solver_status="Maximum_Iterations_Exceeded")  # an ok row that is not an optimal solve
    path.write_text(json.dumps(row))
    rep = build_report(run, plots=False)
    cl = rep.table2.set_index(["seed_mode", "initializer"]).loc[("geometry", "cl")]
    assert (cl.planned, cl.ok, cl.failed, cl.success_rate) == (2, 1, 1, 0.5)
    assert cl.iterations_mean == pytest.approx(cl_geo.iloc[1].iterations) and np.isnan(cl.iterations_std)
    assert "| geometry | CL | 1/2 (50 %) |" in rep.markdown
    (run / "runs" / f"{victim.run_key}.json").unlink()
    assert any("planned runs have no row" in w for w in build_report(run, plots=False).warnings)


def synthetic_run(folder: Path) -> Path:
    """Six tracks of hand-made rows: mc saves iterations on every track (p = 2/64 against cl)."""
    store = ResultStore(folder)
    for k, track in enumerate("abcdef"):
        for init, it in (("cl", 100 + 20 * k), ("mc", 80 + 19 * k), ("f1nn", 100 + 20 * k + (-1) ** k)):
            key = f"{track}-{init}"
            row = dict(run_key=key, run_name="syn", track=track, vehicle="f1", initializer=init, solver="mintime",
                       status="ok", solver_status="Solve_Succeeded", iterations=it, init_time_s=0.0,
                       solve_time_s=it / 10, lap_time_s=90.0, step_m=2.0, step_requested_m=2.0,
                       solver_options='{"seed": "geometry"}', machine="host-a" if k else "host-b",
                       timestamp=f"2026-01-0{k + 1}T00:00:00")
            path = store.run_path(key)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(row))
    return folder


def test_markers_appear_where_both_tests_are_significant(tmp_path):
    rep = build_report(synthetic_run(tmp_path / "syn"), plots=False, track_loader=lambda t, s: None)
    t2 = rep.table2.set_index("initializer")
    assert t2.loc["mc", "sig_iterations_vs_cl"] and t2.loc["mc", "p_wilcoxon_iterations_vs_cl"] == pytest.approx(2 / 64)
    assert not t2.loc["f1nn", "sig_iterations_vs_cl"]
    assert t2.loc["f1nn", "sig_iterations_vs_mc"]  # f1nn is above mc on every track
    mc_line = next(line for line in rep.markdown.splitlines() if line.startswith("| geometry | MC |"))
    nn_line = next(line for line in rep.markdown.splitlines() if line.startswith("| geometry | F1-NN |"))
    assert "†" in mc_line.split("|")[4] and "‡" not in mc_line
    assert "‡" in nn_line.split("|")[4] and "†" not in nn_line.split("|")[4]
    assert r"$^\dagger$" in rep.latex
    assert any("mix hosts" in w for w in rep.warnings)
    assert rep.errors.empty and "Table I is empty: no run of this folder stored a seed line." in rep.markdown


def test_bench_report_command_writes_the_report_folder(tmp_path):
    res = CliRunner().invoke(main, ["report", str(RUN), "--out", str(tmp_path / "r"), "--no-plots"],
                             catch_exceptions=False)
    assert res.exit_code == 0, res.output
    assert "Table II" in res.output and "theirs" in res.output and "Table I" in res.output
    assert (tmp_path / "r" / "report.md").is_file() and (tmp_path / "r" / "tables.tex").is_file()
    assert not (tmp_path / "r" / "plots").exists() and not (RUN / "report").exists()


@pytest.fixture(scope="module")
def qss_run(tmp_path_factory):
    """A real qss run on two generated f1 tracks: cl (generated in ~0 s), shortest, and gt (skipped: no expert line)."""
    out = tmp_path_factory.mktemp("qss")
    res = CliRunner().invoke(main, ["run", "--init", "cl,shortest,gt", "--track", "builtin:hairpin,builtin:chicane",
                                    "--solver", "qss", "--out", str(out), "--name", "qss"], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    return out / "qss"


def test_a_qss_run_reports_no_published_numbers_and_no_percentages_of_nothing(qss_run, tmp_path):
    res = CliRunner().invoke(main, ["report", str(qss_run), "--out", str(tmp_path / "r"), "--no-plots"],
                             catch_exceptions=False)
    assert res.exit_code == 0, res.output
    md = (tmp_path / "r" / "report.md").read_text()
    for text in (md, res.output):
        assert "521.6" not in text and "theirs" not in text  # the study measured mintime, not qss
        assert "Table I is empty: no track of this run has an expert line" in text
        assert "Left out where every track skipped them: GT (e.g. track builtin:" in text
    rows = stored(qss_run)
    t2 = build_report(qss_run, tmp_path / "again", plots=False).table2.set_index("initializer")
    # cl's total time (generation ~0 s + a qss solve) is under 0.1 s: no relative change against it
    assert rows[rows.initializer == "cl"].eval("init_time_s + solve_time_s").max() < 0.1
    assert t2.filter(like="rel_total_time_s").isna().all().all()
    assert t2.filter(like="rel_init_time_s").isna().all().all()
    # the lap time is a base: shortest against cl, the mean over the two tracks
    lap = rows[rows.status == "ok"].pivot(index="track", columns="initializer", values="lap_time_s")
    assert t2.loc["shortest", "rel_lap_time_s_vs_cl"] == pytest.approx(lap.shortest.mean() / lap.cl.mean() - 1)
    table = first_table(md.split("## Table II", 1)[1])
    assert not {"Δtotal vs CL", "iterations", "worst iter.", "seed mode"} & set(table[0])  # "–" in every row
    assert [r["init"] for r in table] == ["CL", "shortest"]  # gt ran nowhere: said under the table
    assert [r["Δlap vs CL"] for r in table] == ["+0.00 %", f"{100 * (lap.shortest.mean() / lap.cl.mean() - 1):+.2f} %"]


def first_table(md: str) -> list[dict]:
    """The first Markdown table in ``md`` as one dict per row."""
    block = md[md.index("\n|") + 1:].split("\n\n", 1)[0].splitlines()
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in block]
    return [dict(zip(cells[0], row)) for row in cells[2:]]


def stored(run: Path) -> pd.DataFrame:
    return pd.DataFrame([json.loads(p.read_text()) for p in sorted((run / "runs").glob("*.json"))])


def test_report_refuses_a_row_of_the_wrong_type_in_one_line(qss_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(qss_run, run)
    path = sorted((run / "runs").glob("*.json"))[0]
    row = json.loads(path.read_text())
    path.write_text(json.dumps({**row, "lap_time_s": "fast"}))
    res = CliRunner().invoke(main, ["report", str(run), "--no-plots"])
    assert res.exit_code == 2
    assert res.output.strip() == f"error: {path}: field 'lap_time_s' must be a number or null (got \"fast\"); fix or delete the file"


def test_report_reads_no_file_outside_the_run_folder(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(RUN, run)
    rows = stored(run)
    victim = rows[rows.initializer == "cl"].sort_values("run_key").iloc[0]
    outside = tmp_path / "outside.parquet"
    shutil.copyfile(run / victim.seed_file, outside)  # a readable file: only the path is wrong
    path = run / "runs" / f"{victim.run_key}.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), "seed_file": "../outside.parquet"}))
    res = CliRunner().invoke(main, ["report", str(run), "--no-plots"])  # absolute paths: test_results.py
    assert res.exit_code == 2 and res.output.count("\n") == 1
    assert f"{path}: field 'seed_file' = '../outside.parquet' leaves the run folder" in res.output
