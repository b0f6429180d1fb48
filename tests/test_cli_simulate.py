"""``his-exudyn simulate``: files, header, summary, and one-line errors with exit code 2."""

import csv

import numpy as np
import pytest

from his_exudyn.cli import main


def test_simulate_writes_response_csv_and_png(tmp_path, capsys):
    out = tmp_path / "roll"
    assert main(["simulate", "--case", "roll", "--height", "0.02", "--t-end", "0.5", "--out", str(out),
                 "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "theta" in text and "A.accumulator" in text and "compute" in text
    with open(out / "response.csv") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    assert header[:5] == ["t", "y_wl", "y_wr", "y_v", "theta"]
    assert "p_A.chamber_left_upper" in header and "Q_B.pipe_long" in header
    data = np.array(rows[1:], float)
    assert data.shape == (501, len(header))
    assert data[-1, 0] == pytest.approx(0.5)
    assert data[-1, header.index("y_wl")] == pytest.approx(0.02, rel=0.05)
    assert (out / "response.png").stat().st_size > 10_000
    assert not list(out.glob(".*.tmp*"))   # no temporary files left behind


def test_no_plot_and_overrides(tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["simulate", "--case", "bounce", "--t-end", "0.2", "--out", str(out), "--no-plot",
                 "--set", "pipes.elements_per_pipe=2", "--quiet"]) == 0
    assert (out / "response.csv").exists() and not (out / "response.png").exists()
    header = (out / "response.csv").read_text().splitlines()[0].split(",")
    assert "Q_A.pipe_long.2" in header


@pytest.mark.parametrize("argv, message", [
    (["--set", "fluid.densty=900"], "error: "),
    (["--set", "accumulator.precharge_pressure=3e6"], "is not below fluid.mean_pressure"),
    (["--height", "5"], "beyond road.max_height = 0.15 m"),
    (["--params", "/nonexistent/p.toml"], "parameter file /nonexistent/p.toml not found"),
])
def test_bad_input_is_one_line_and_exit_code_2(tmp_path, capsys, argv, message):
    out = tmp_path / "x"
    code = main(["simulate", "--case", "bounce", "--t-end", "0.1", "--out", str(out), "--quiet"] + argv)
    err = capsys.readouterr().err
    assert code == 2
    assert message in err
    assert "Traceback" not in err
    assert all(line.startswith("error: ") for line in err.strip().splitlines())
    assert not (out / "response.csv").exists()


def test_unknown_flag_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as e:
        main(["simulate", "--cas", "roll", "--out", "x"])
    assert e.value.code == 2
    assert capsys.readouterr().err.startswith("error: ")


def test_outputs_are_one_transaction_with_a_manifest(tmp_path, capsys):
    import json
    out = tmp_path / "r"
    assert main(["simulate", "--case", "roll", "--height", "0.01", "--t-end", "0.1", "--out", str(out),
                 "--quiet"]) == 0
    assert (out / "response.png").exists()
    # a second run without a plot replaces the whole set: no stale figure is left to look current
    assert main(["simulate", "--case", "roll", "--height", "0.01", "--t-end", "0.1", "--out", str(out),
                 "--quiet", "--no-plot"]) == 0
    text = capsys.readouterr().out
    assert not (out / "response.png").exists() and "response.png" not in text.splitlines()[-1]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["complete"] is True and list(manifest["files"]) == ["response.csv"]
    assert manifest["files"]["response.csv"]["bytes"] == (out / "response.csv").stat().st_size
