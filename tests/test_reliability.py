"""Regression tests of beekin's reliability promises (docs/reliability.md): atomic outputs, one
writer per study database, foreign/damaged/read-only databases refused, bounded parsing, names
printed literally, budgets never exceeded. Each runs the real command (beekin.cli.main) or API."""

import os
import sqlite3
import subprocess
import sys

import numpy as np
import pytest

import beekin
from beekin.cli import main
from beekin.exceptions import BeekinError, InvalidInputError, RobotModelError
from beekin.experiments.grid import Grid, load_grid
from beekin.experiments.study_store import StudyStore
from beekin.robot.dh_file import load_dh_file

ARM = """name = "NAME"
[[joints]]
alpha = 0
a = 0.3
d = 0
name = "JOINT"
[[joints]]
alpha = 0
a = 0.25
d = 0
"""


def cli(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_failed_solve_batch_leaves_the_previous_output(tmp_path, capsys):
    targets = tmp_path / "t.csv"
    targets.write_text("x,y,z\n0.4,0.1,0.3\n")
    out = tmp_path / "res.csv"
    out.write_text("previous results\n")
    code, _, err = cli(capsys, "solve-batch", "puma560", "--targets", str(targets), "--out", str(out),
                       "--param", "nosuch=1")
    assert code == 2 and "nosuch" in err
    assert out.read_text() == "previous results\n"
    code, _, _ = cli(capsys, "solve-path", "puma560", "--targets", str(targets), "--out", str(out),
                     "--param", "nosuch=1")
    assert code == 2 and out.read_text() == "previous results\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res.csv", "t.csv"]  # no temporary left


def test_atomic_path_keeps_the_old_file_on_error(tmp_path):
    from beekin._files import atomic_path

    out = tmp_path / "x.csv"
    out.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(out) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert out.read_text() == "old" and os.listdir(tmp_path) == ["x.csv"]
    with atomic_path(out) as tmp:
        tmp.write_text("new")
    assert out.read_text() == "new" and os.listdir(tmp_path) == ["x.csv"]


def test_solve_path_refuses_a_bad_plot_name_before_the_work(tmp_path, capsys):
    targets = tmp_path / "t.csv"
    targets.write_text("x,y,z\n0.4,0.1,0.3\n")
    code, _, err = cli(capsys, "solve-path", "puma560", "--targets", str(targets), "--out",
                       str(tmp_path / "p.csv"), "--plot", str(tmp_path / "p.txt"))
    assert code == 2 and ".png" in err and not (tmp_path / "p.csv").exists()


def test_compare_refuses_a_closed_form_solver(tmp_path, capsys):
    code, _, err = cli(capsys, "compare", "puma560", "--solvers", "analytic", "--runs", "2",
                       "--out", str(tmp_path / "c"))
    assert code == 2 and "analytic" in err


# ---- study databases -------------------------------------------------------------------------

GRID = Grid("mabc", (("np", (10, 20)),), (("mcn", 5),))


def test_second_writer_is_refused_naming_the_holder(tmp_path):
    db = tmp_path / "s.db"
    with StudyStore.open(db, grid=GRID, robot="puma560", seed=0):
        with pytest.raises(InvalidInputError, match=rf"in use by another beekin study \(pid {os.getpid()} on"):
            StudyStore.open(db, grid=GRID, robot="puma560", seed=0)
        # another process is refused too (flock is per open file, so this holds across processes)
        code = ("import sys; from beekin.experiments.study_store import StudyStore; "
                "from beekin.experiments.grid import Grid\n"
                "try:\n StudyStore.open(sys.argv[1], grid=Grid('mabc', (('np', (10, 20)),), (('mcn', 5),)), "
                "robot='puma560', seed=0)\nexcept Exception as e: print(e); sys.exit(3)")
        proc = subprocess.run([sys.executable, "-c", code, str(db)], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 3 and "in use by another beekin study" in proc.stdout
    with StudyStore.open(db, grid=GRID, robot="puma560", seed=0) as store:  # released on close
        assert store.count_done(2, 1) == 0


def test_foreign_sqlite_file_is_refused_untouched(tmp_path):
    db = tmp_path / "foreign.db"
    conn = sqlite3.connect(db)
    conn.executescript("CREATE TABLE meta (k TEXT); CREATE TABLE sets (a INT); CREATE TABLE runs (b INT);"
                       "INSERT INTO meta VALUES ('mine');")
    conn.commit()
    conn.close()
    before = db.read_bytes()
    with pytest.raises(InvalidInputError, match="not a beekin study"):
        StudyStore.open(db, grid=GRID, robot="puma560", seed=0)
    assert db.read_bytes() == before and not (tmp_path / "foreign.db-wal").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes read-only files")
def test_read_only_database_is_refused_before_any_work(tmp_path):
    db = tmp_path / "s.db"
    StudyStore.open(db, grid=GRID, robot="puma560", seed=0).close()
    db.chmod(0o444)
    with pytest.raises(InvalidInputError, match="read-only"):
        StudyStore.open(db, grid=GRID, robot="puma560", seed=0)


def _study_with_runs(db, grid, per_set=2):
    with StudyStore.open(db, grid=grid, robot="puma560", seed=0) as store:
        rows = [(s, r, 7, 0.1, 0.2, 0.3, 1e-6 * (s + 1), 0.01, 10, 2)
                for s in range(len(grid)) for r in range(per_set)]
        store.add_runs(rows)


@pytest.mark.parametrize("damage, message", [
    ("UPDATE meta SET value = '{not json' WHERE key = 'grid'", "cannot be read"),
    ("DELETE FROM sets WHERE set_index = 1", "lacks"),
    ("UPDATE runs SET position_error = 'oops' WHERE set_index = 0 AND run_index = 0", "not a number"),
])
def test_analyse_refuses_a_damaged_database(tmp_path, capsys, damage, message):
    db = tmp_path / "s.db"
    _study_with_runs(db, GRID)
    conn = sqlite3.connect(db)
    conn.execute(damage)
    conn.commit()
    conn.close()
    code, _, err = cli(capsys, "analyse", str(db), "--out", str(tmp_path / "a"))
    assert code == 2 and message in err and "Traceback" not in err


def test_analyse_refuses_an_empty_cell(tmp_path, capsys):
    grid = Grid("mabc", (("np", (10, 20)), ("mr", (0.3, 0.6))), (("mcn", 5),))
    db = tmp_path / "s.db"
    with StudyStore.open(db, grid=grid, robot="puma560", seed=0) as store:
        store.add_runs([(s, r, 7, 0.1, 0.2, 0.3, 1e-6 * (s + 1), 0.01, 10, 2)
                        for s in range(3) for r in range(3)])  # set 3 (np 20, mr 0.6) has no run
    code, out, err = cli(capsys, "analyse", str(db), "--json", "--out", str(tmp_path / "a"))
    assert code == 2 and "no stored run for the set" in err


# ---- bounded parsing -------------------------------------------------------------------------

def test_yaml_alias_bomb_is_refused_quickly(tmp_path):
    lines = ['a0: &a0 ["xxxxxxxxxxxxxxxxxxxx", "xxxxxxxxxxxxxxxxxxxxxx"]']
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    for key in ("name", "source"):
        path = tmp_path / f"bomb_{key}.yaml"
        path.write_text("\n".join(lines).replace("a0:", f"{key}:", 1) if False else
                        f"{key}: " + "[" + ", ".join(["*a8"] * 9) + "]\n" + "\n".join(lines) + "\n")
        with pytest.raises(RobotModelError, match="expands to more than|YAML"):
            load_dh_file(path)
    path = tmp_path / "cycle.yaml"
    path.write_text("source: &a [&b [*a]]\n")
    with pytest.raises(RobotModelError, match="its own ancestor"):
        load_dh_file(path)


@pytest.mark.parametrize("suffix, body, message", [
    (".toml", b'name = "\xff"\n', "not UTF-8"),
    (".yaml", b"name: \xfe\xff\n", "not UTF-8"),
    (".toml", b"[[joints]]\nalpha = 0\na = 99999999999999999999\nd = 0\n", "beyond"),
    (".toml", b"[[joints]]\nalpha = 0\na = 1e308\nd = 1e308\n", "beyond"),
    (".toml", b"[[joints]]\nalpha = 0\na = " + b"9" * 5000 + b"\nd = 0\n", "not valid TOML"),
    (".json", b'{"joints": ' + b"[" * 100000 + b"]" * 100000 + b"}", "nested too deeply"),
])
def test_robot_file_errors_are_one_line(tmp_path, suffix, body, message):
    path = tmp_path / f"arm{suffix}"
    path.write_bytes(body)
    with pytest.raises(RobotModelError, match=message) as info:
        load_dh_file(path)
    assert len(str(info.value)) < 400


@pytest.mark.parametrize("name, body, message", [
    ("g.toml", b'[factors]\nnp = [10]\n# \xff\n', "not UTF-8"),
    ("g.json", b'{"factors": ' + b"[" * 100000 + b"]" * 100000 + b"}", "nested too deeply"),
    ("g.json", b'{"factors": {"np": [' + b"9" * 5000 + b"]}}", "malformed JSON"),
    ("g.toml", b'[factors]\nnp = [[1], {a = 1}]\n', "not a number"),
    ("g.yaml", b"factors: {np: [10]}\n", "a grid file is TOML, or JSON named .json"),
])
def test_grid_file_errors_are_one_line(tmp_path, name, body, message):
    path = tmp_path / name
    path.write_bytes(body)
    with pytest.raises(BeekinError, match=message):
        load_grid(path)


def test_fixed_grid_value_is_reported_at_its_own_key_and_line(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text('solver = "mabc"\n[factors]\nnp = [10, 20]\n[fixed]\nsn = 99999999999999999999\n')
    with pytest.raises(BeekinError, match=r"line 5, key 'sn'"):
        load_grid(path)


# ---- untrusted names print literally ----------------------------------------------------------

def test_markup_in_robot_names_prints_literally(tmp_path, capsys):
    path = tmp_path / "arm.toml"
    path.write_text(ARM.replace("NAME", "arm[/bold] [left]").replace("JOINT", "[link=https://evil.example]x[/link]"))
    code, out, err = cli(capsys, "robots", "--show", str(path))
    assert code == 0, err
    assert "arm[/bold] [left]" in out and "[link=" in out  # the joint name's text (the column may wrap it)
    assert "\x1b]8;" not in out  # no hyperlink escape sequence


@pytest.mark.parametrize("command", [["robots", "--show", "FILE"], ["solve", "FILE", "--position", "0.4", "0.1", "0"],
                                     ["fk", "FILE", "0", "0"], ["solve", "FILE", "--position", "0.4", "0.1", "0", "--all"]])
def test_emoji_codes_markup_and_escapes_in_names_print_literally(tmp_path, capsys, monkeypatch, command):
    monkeypatch.setenv("COLUMNS", "250")  # no cell of rich's tables cut short
    path = tmp_path / ":x:arm[bold].toml"
    path.write_text(ARM.replace("NAME", "root:x:0:smile:[red]R[/red]\\u001b]8;;https://evil.example\\u0007")
                    .replace("JOINT", ":thumbs_up:[link=https://evil.example]J[/link]")
                    + '[poses]\n":heart:[b]home" = [0, 0]\n')
    code, out, err = cli(capsys, *[str(path) if a == "FILE" else a for a in command])
    assert code in (0, 1), err
    assert "root:x:0:smile:[red]R[/red]\\x1b]8;;https://evil.example\\x07" in out
    if command[0] == "robots":
        assert ":x:arm[bold].toml" in out and ":thumbs_up:[link=https://evil.example]J[/link]" in out
        assert ":heart:[b]home" in out
    assert not {"\u274c", "\U0001f604", "\U0001f44d", "\u2764", "\x1b", "\x07"} & set(out + err)


def test_obstacle_names_print_literally(tmp_path, capsys, monkeypatch):
    from pathlib import Path

    monkeypatch.setenv("COLUMNS", "250")
    scene = tmp_path / "scene.toml"
    scene.write_text('[[obstacle]]\nname = ":x:[link=https://evil.example]board[/link]"\nshape = "box"\n'
                     'center = [0.45, 0, 0.62]\nsize = [0.3, 0.6, 0.04]\n')
    robot = Path(__file__).parent / "data" / "collision_arm.urdf"
    code, out, err = cli(capsys, "solve", str(robot), "--position", "0.55", "0", "0.25", "--scene", str(scene))
    assert code in (0, 1), err
    assert ":x:[link=https://evil.example]board[/link]" in out and "\x1b" not in out and "\u274c" not in out


def test_cli_errors_show_control_characters_as_escapes(tmp_path, capsys):
    code, out, err = cli(capsys, "fk", str(tmp_path / "no\x1b]0;title\x07\nsuch.toml"), "0")
    assert code == 2 and err.count("\n") == 1 and "\x1b" not in err and "\\x1b]0;title\\x07\\nsuch.toml" in err


# ---- budgets -----------------------------------------------------------------------------------

@pytest.mark.parametrize("options", [{}, {"central_starts": 0}, {"q_ref": [0.1] * 6, "posture_weight": 0.1}])
@pytest.mark.parametrize("max_nfev", [1, 2, 3, 4, 5, 7, 13])
def test_hybrid_never_exceeds_its_budget(puma, max_nfev, options):
    # the central samples, the colony's initial sources and the polishing all count
    for target in ([0.4, 0.1, 0.3], [3.0, 0.0, 0.0]):  # reachable, and far out of reach (the budget binds)
        result = beekin.solve(puma, target, max_nfev=max_nfev, seed=1, **options)
        assert result.nfev <= max_nfev
        assert result.position_error == pytest.approx(
            np.linalg.norm(beekin.fk(puma, result.q)[:3, 3] - target), abs=1e-12)


@pytest.mark.parametrize("max_nfev", [1, 2, 3, 4, 6, 11, 25, 40])
def test_hybrid_with_collisions_never_exceeds_its_budget(max_nfev):
    from pathlib import Path

    robot = beekin.load_robot(Path(__file__).parent / "data" / "collision_arm.urdf")
    scene = beekin.Scene(margin=0.01).add_box([0.45, 0, 0.62], [0.3, 0.6, 0.04], name="board")
    for target in ([0.55, 0.0, 0.25], [0.45, 0.0, 0.62]):  # one reachable clear, one inside the board
        for options in ({"x0": [0.0, -1.2, 1.5, 0.0]}, {}, {"central_starts": 0}):  # given, central, colony starts
            result = beekin.solve(robot, target, max_nfev=max_nfev, seed=0, scene=scene, self_collision=True,
                                  **options)
            assert result.nfev <= max_nfev


def test_analyse_failing_midway_keeps_the_previous_outputs(tmp_path, capsys, monkeypatch):
    db = tmp_path / "s.db"
    _study_with_runs(db, GRID, per_set=3)
    out = tmp_path / "a"
    code, _, err = cli(capsys, "analyse", str(db), "--out", str(out))
    assert code == 0, err
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert sorted(before) == ["anova.csv", "effects.png", "table2.csv", "table2.md"]

    import beekin.plotting.study

    def broken(result, path):
        raise InvalidInputError("the figure failed")

    monkeypatch.setattr(beekin.plotting.study, "plot_effects", broken)
    with StudyStore.open(db, grid=GRID, robot="puma560", seed=0) as store:  # new runs: new tables
        store.add_runs([(s, 3, 7, 0.1, 0.2, 0.3, 1e-3 * (s + 1), 0.02, 10, 2) for s in range(len(GRID))])
    code, _, err = cli(capsys, "analyse", str(db), "--out", str(out))
    assert code == 2 and "the figure failed" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # every file as it was, no temporary left


@pytest.mark.parametrize("rows, options, message", [
    ([["a", 0, 0, 0]], {}, "D-H rows .* must be numbers"),
    ([[0, 0, 0, 0], [0, 0, 0]], {}, "D-H rows .* must be numbers"),  # ragged
    ([[0, 1e308, 1e308, 0]], {}, "beyond 1e\\+06 m"),
    ([[0, 0.3, 0, 0]], {"limits": [["x", 1]]}, "limits .* must be numbers"),
    ([[0, 0.3, 0, 0]], {"base": "abc"}, "base .* must be numbers"),
])
def test_from_dh_refuses_bad_tables_with_its_own_error(rows, options, message):
    with pytest.raises(RobotModelError, match=message) as info:
        beekin.from_dh(rows, **options)
    assert isinstance(info.value, ValueError)  # as numpy's own error was


def test_compare_refuses_a_huge_tool_point_before_the_workers_start(tmp_path, capsys):
    code, _, err = cli(capsys, "compare", "puma560", "--solvers", "mabc", "--runs", "2", "--workers", "2",
                       "--tool", "1e300", "0", "0", "--out", str(tmp_path / "c"))
    assert code == 2 and "tool point" in err and "beyond" in err and "Traceback" not in err
    assert not (tmp_path / "c").exists() or not any((tmp_path / "c").iterdir())


def test_xacro_errors_are_one_line(tmp_path):
    pytest.importorskip("xacro")
    path = tmp_path / "arm.urdf.xacro"
    path.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="r">'
                    '<xacro:property name="p" value="$(arg nosuch_default)"/><link name="${p}"/></robot>')
    with pytest.raises(RobotModelError) as info:
        beekin.load_robot(path, xacro_args={"other": "1"})
    assert "\n" not in str(info.value) and len(str(info.value)) < 600
    path.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="r"><link name="${undefined_name}"/></robot>')
    with pytest.raises(RobotModelError) as info:
        beekin.load_robot(path)
    assert "\n" not in str(info.value) and len(str(info.value)) < 600


@pytest.mark.parametrize("solver, param", [("mabc", "mcn=nan"), ("mabc", "mcn=inf"), ("mabc", "mcn=1e12"),
                                           ("mabc", "sn=1e8"), ("hs", "hms=1e8"), ("hybrid", "sn=1e8"),
                                           ("hybrid", "max_nfev=1e18")])
def test_huge_or_non_finite_parameters_are_refused_before_any_allocation(capsys, solver, param):
    code, _, err = cli(capsys, "solve", "puma560", "--position", "0.4", "0.1", "0.3", "--solver", solver,
                       "--param", param)
    assert code == 2 and param.split("=")[0] in err and ("out of range" in err or "finite" in err)


def test_a_grid_with_a_huge_factor_level_is_refused_before_the_study(tmp_path, capsys):
    grid = tmp_path / "g.toml"
    grid.write_text('solver = "mabc"\n[factors]\nmcn = [1e12]\nnp = [10]\n')
    code, _, err = cli(capsys, "study", "--grid", str(grid), "--db", str(tmp_path / "s.db"), "--no-progress")
    assert code == 2 and "line 3, key 'mcn'" in err and "out of range" in err
    assert not (tmp_path / "s.db").exists()
