"""Table 1 reproduction: identification converges to the eigen-analysis on small bumps, and
the table1 command writes every table and figure it promises."""

import json

import numpy as np
import pytest

from his_exudyn.cli import main
from his_exudyn.report.paper import TABLE1
from his_exudyn.report.table1 import reproduce


@pytest.fixture(scope="module")
def small():
    return reproduce(heights=(0.002,), with_tmm=False)


@pytest.mark.parametrize("name", ["bounce", "roll", "hop1", "hop2"])
def test_small_bump_identification_reproduces_the_eigen_analysis(small, name):
    lam = small.identified[0.002][name][0]
    ref = small.eigen.mode(name).eigenvalue
    assert abs(lam - ref) / abs(ref) < 0.01
    # shapes too: the identified shape of the excited DOFs matches the eigenvector (MAC)
    assert small.identified[0.002][name][2] > 0.99


def test_eigen_analysis_against_the_papers_free_vibration_column(small):
    tol = {"bounce": 0.02, "roll": 0.02, "hop1": 0.02, "hop2": 0.05}
    for name, e in small.eigenvalue_errors().items():
        assert e["eigen vs paper free"] < tol[name], name


def test_markdown_and_csv_carry_every_mode_and_the_paper_values(small):
    md = small.markdown()
    for name in TABLE1:
        assert f"| {name} | Re lambda [1/s] | {TABLE1[name]['free'].eigenvalue.real:.3f}" in md
    header, rows = small.csv_rows()
    assert header[:4] == ["mode", "quantity", "paper_free", "paper_transient"]
    assert len(rows) == 4 * (6 + 2 * 4)
    assert all(len(r) == len(header) for r in rows)


def test_table1_command_writes_tables_figures_and_json(tmp_path, capsys):
    out = tmp_path / "t1"
    assert main(["table1", "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["eigen"]) == {"bounce", "roll", "hop1", "hop2"}
    assert data["errors"]["roll"]["eigen vs paper free"] == pytest.approx(0.0144, abs=0.001)
    for f in ["table1.md", "table1.csv", "table1.json", "amplitude.md", "amplitude.csv",
              "amplitude.png", "fig3_bounce_response.png", "fig4_roll_response.png",
              "pole_map.png", "mode_shapes.png", "stabilisation_bounce.png", "stabilisation_roll.png"]:
        assert (out / f).stat().st_size > 200, f
    # the amplitude study converges to the eigen-analysis as the bump shrinks
    roll = [r for r in data["amplitude"] if r["mode"] == "roll"]
    errs = [r["err_vs_eigen"] for r in sorted(roll, key=lambda r: r["height_m"])]
    assert errs[0] < 1e-3 and errs[0] <= errs[-1]
    assert np.all(np.isfinite(errs))


def test_identify_case_names_the_modes_after_the_model(capsys):
    assert main(["identify", "--case", "roll", "--height", "0.002", "--order", "16", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    named = {m["name"]: m for m in out["modes"] if m.get("name")}
    assert {"roll", "hop2"} <= set(named)
    assert named["roll"]["eigenvalue"] == pytest.approx([-6.759, 14.849], abs=0.01)
    assert named["hop2"]["zeta"] == pytest.approx(0.936, abs=0.01)
