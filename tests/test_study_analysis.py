"""`beekin analyse`: ANOVA + Duncan on a synthetic study with known effects, outputs, CLI."""

import csv
import json

import numpy as np
import pytest

from beekin.cli import main
from beekin.exceptions import InvalidInputError
from beekin.experiments.analysis import ERROR_FLOOR, analyse_study, choose
from beekin.experiments.study import Grid
from beekin.experiments.study_store import StudyStore

GRID = Grid("mabc", (("np", (10, 20, 30)), ("mr", (0.5, 0.9))))
RUNS = 20


@pytest.fixture(scope="module")
def synthetic_db(tmp_path_factory):
    """log10(error) = -3 - (index of np) + N(0, 0.05): np has a 10x effect per level, mr none.
    time = 1 ms + 0.5 ms * (mr == 0.9) + N(0, 1 us): mr has the only time effect."""
    db = tmp_path_factory.mktemp("an") / "syn.db"
    rng = np.random.default_rng(0)
    rows = []
    for s, levels in enumerate(GRID.sets()):
        for r in range(RUNS):
            log_err = -3.0 - GRID.factors[0][1].index(levels["np"]) + rng.normal(0, 0.05)
            t = 1e-3 + 5e-4 * (levels["mr"] == 0.9) + rng.normal(0, 1e-6)
            rows.append((s, r, s * 100 + r, 0.1, 0.2, 0.3, 10.0**log_err, t, 100, 10))
    with StudyStore.open(db, grid=GRID, robot="puma560", seed=0) as store:
        store.add_runs(rows)
    return db


def test_anova_and_duncan_find_the_known_effects(synthetic_db):
    res = analyse_study(synthetic_db)
    assert res.runs == 6 * RUNS and res.factors == ["np", "mr"] and res.interactions == {"error": 2, "time": 2}
    p = {(a["response"], a["source"]): a["p_value"] for a in res.anova}
    assert p[("error", "np")] < 1e-50 and p[("error", "mr")] > 0.01 and p[("error", "np:mr")] > 0.01
    assert p[("time", "mr")] < 1e-50 and p[("time", "np")] > 0.01
    err = res.duncan["np"]["error"]
    assert [r["value"] for r in err] == [30, 20, 10] and [r["letters"] for r in err] == ["a", "b", "c"]
    for row, expected in zip(err, (-5.0, -4.0, -3.0)):
        assert row["mean_log10"] == pytest.approx(expected, abs=0.03)
        assert row["geo_mean"] == pytest.approx(10.0 ** row["mean_log10"])
        assert row["n"] == 2 * RUNS
    assert [r["letters"] for r in res.duncan["mr"]["error"]] == ["a", "a"]
    tim = res.duncan["mr"]["time"]
    assert [r["value"] for r in tim] == [0.5, 0.9] and [r["letters"] for r in tim] == ["a", "b"]
    assert tim[1]["mean"] - tim[0]["mean"] == pytest.approx(5e-4, abs=2e-6)
    # choice: np only 30 is in 'a'; mr both in 'a' for error, 0.5 is faster
    assert res.choice == {"np": 30, "mr": 0.5}


def test_choice_rule_by_hand():
    duncan = {"np": {"error": [{"value": 30, "letters": "a"}, {"value": 16, "letters": "a"},
                               {"value": 20, "letters": "b"}],
                     "time": [{"value": 16, "mean": 0.2}, {"value": 20, "mean": 0.25}, {"value": 30, "mean": 0.3}]}}
    assert choose(duncan) == {"np": 16}  # the paper's own pick: NP 16 is 'a' for error and cheaper than 30


def test_error_floor_keeps_exact_zeros_finite(tmp_path):
    db = tmp_path / "z.db"
    grid = Grid("mabc", (("np", (10, 20)),))
    with StudyStore.open(db, grid=grid, robot="puma560", seed=0) as store:
        store.add_runs([(s, r, r, 0, 0, 0, 0.0 if s == 0 else 1e-3 * (1 + r), 0.01, 1, 1)
                        for s in range(2) for r in range(4)])
    res = analyse_study(db)
    err = res.duncan["np"]["error"]
    assert err[0]["value"] == 10 and err[0]["mean_log10"] == np.log10(ERROR_FLOOR)


def test_outputs_and_cli_json(synthetic_db, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["analyse", str(synthetic_db), "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"anova", "duncan", "choice"} <= set(data) and set(data["duncan"]) == {"np", "mr"}
    assert set(data["duncan"]["np"]) == {"error", "time"} and data["choice"] == {"np": 30, "mr": 0.5}
    for name in ("table2.md", "table2.csv", "anova.csv", "effects.png"):
        assert (out / name).stat().st_size > 0
    with (out / "table2.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * (3 + 2)
    first = rows[0]
    assert (first["factor"], first["response"], first["rank"], first["value"], first["subset"]) == \
        ("np", "error", "1", "30", "a")
    with (out / "anova.csv").open() as fh:
        sources = [(r["response"], r["source"]) for r in csv.DictReader(fh)]
    assert ("error", "np:mr") in sources and ("time", "Residual") in sources
    md = (out / "table2.md").read_text()
    assert "## np" in md and "| np | 30 |" in md


def test_analyse_bad_input(tmp_path, capsys):
    assert main(["analyse", str(tmp_path / "missing.db")]) == 2
    assert "no study database" in capsys.readouterr().err
    not_db = tmp_path / "x.db"
    not_db.write_text("hello, not sqlite " * 100)
    assert main(["analyse", str(not_db)]) == 2
    assert "not a readable beekin study" in capsys.readouterr().err
    with pytest.raises(InvalidInputError, match="alpha"):
        analyse_study(not_db, alpha=1.5)
