"""`wolfnav bench functions` in reduced size: the equal-evaluation GWO row and the shifted table."""
from __future__ import annotations

import json

import numpy as np

from wolfnav.bench import functions
from wolfnav.cli import main as cli_main
from wolfnav.bench.testfunctions import FUNCTIONS, shift_vector, shifted


def test_gwo_at_equal_evaluations_spends_what_gsgwo_spent():
    table = functions.run_table(["f1"], runs=2, iterations=12, population=8)
    row = table["f1"]
    assert set(row) == {*functions.ALGORITHMS, functions.EQUAL_EVALS}
    # GWO spends N per iteration plus N for the first pack: equal to gsgwo's within one iteration
    assert abs(row[functions.EQUAL_EVALS]["evals"] - row["gsgwo"]["evals"]) < 8
    assert row["gwo"]["evals"] == 8 * 13
    assert all(len(v["curve"]) == 12 for v in row.values())


def test_shifted_functions_keep_value_and_box_and_move_the_minimum():
    for key in ("f1", "f2", "f3", "f4", "f5", "f6"):
        f, s, o = FUNCTIONS[key], shifted(key), shift_vector(key)
        assert s.bounds[0].tolist() == f.bounds[0].tolist() and s.minimum == f.minimum == 0.0
        assert np.all(np.abs(o) <= 0.8 * f.bound) and np.linalg.norm(o) > 0.1 * f.bound
        assert abs(s.fn(o[None])[0]) < 1e-12 and s.fn(np.zeros((1, f.dim)))[0] > 1e-3
    assert shifted("f7") is FUNCTIONS["f7"]  # its minima are off the origin already
    assert shift_vector("f1").tolist() == shift_vector("f1").tolist()  # fixed, not drawn per call


def test_shifted_table_command_writes_its_json(tmp_path, capsys):
    code = cli_main(["bench", "functions", "--runs", "2", "--iterations", "5", "--population", "6",
                     "--functions", "f1,f5", "--shifted", "--no-plot", "--out", str(tmp_path)])
    assert code == 0
    out = capsys.readouterr().out
    assert "shifted" in out and functions.EQUAL_EVALS in out
    (path,) = tmp_path.glob("functions-shifted-*.json")
    doc = json.loads(path.read_text())
    assert doc["shifted"] is True and doc["machine"]
    rows = {(r["function"], r["algorithm"]): r for r in doc["rows"]}
    assert len(rows) == 2 * (len(functions.ALGORITHMS) + 1)
    assert all(np.isfinite(r["mean"]) and r["paper_mean"] == "n/a" for r in rows.values())
