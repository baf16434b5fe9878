"""Property-based fuzzing (hypothesis) of every parser and of the CLI, against beekin's contract:
exit status 0, 1 or 2 and never a traceback; an error is a BeekinError with one line; a reported
success re-checks against an independent FK (the numpy reference); an existing output is never
damaged by a failing run.

Profiles: "ci" (default, a few examples each: seconds) and "fuzz" (many more), chosen with
BEEKIN_FUZZ_PROFILE=fuzz, or `make fuzz`."""

import json
import os
import string

import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from beekin.cli import main
from beekin.exceptions import BeekinError
from beekin.experiments.grid import load_grid
from beekin.kinematics.reference import fk_reference
from beekin.robot.dh_file import load_dh_file
from beekin.robot.urdf import load_urdf
from beekin.targets_io import read_targets

settings.register_profile("ci", max_examples=15, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
settings.register_profile("fuzz", max_examples=600, deadline=None,
                          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
settings.load_profile(os.environ.get("BEEKIN_FUZZ_PROFILE", "ci"))

# bytes close to the formats (their punctuation and key words) find more than uniform noise
TOKENS = ["[", "]", "{", "}", "=", ":", ",", '"', "\n", " ", "-", "&a", "*a", "!!python/object", "1e308",
          "99999999999999999999", "nan", "inf", "joints", "alpha", "a", "d", "theta", "limits", "type",
          "name", "[[joints]]", "[factors]", "[fixed]", "np", "mr", "sn", "mcn", "<robot", "<link",
          "<joint", "name=", "/>", ">", "</robot>", "x,y,z", "qw,qx,qy,qz", "0.4", "1", "0", "\xff"]
text_soup = st.lists(st.sampled_from(TOKENS) | st.text(string.printable, max_size=6), max_size=60).map("".join)
raw_bytes = st.binary(max_size=300)
content = st.one_of(text_soup.map(lambda t: t.encode("utf-8", "surrogatepass")), raw_bytes)


def _one_line_error(call):
    """call() either succeeds or raises a BeekinError with a short, one-line message."""
    try:
        return call()
    except BeekinError as exc:
        assert "\n" not in str(exc).strip() and len(str(exc)) < 2000, str(exc)[:300]
        return None


@pytest.mark.parametrize("suffix", [".toml", ".yaml", ".json"])
@given(data=content)
def test_dh_files_fuzz(tmp_path, suffix, data):
    path = tmp_path / f"arm{suffix}"
    path.write_bytes(data)
    robot = _one_line_error(lambda: load_dh_file(path))
    if robot is not None:  # a robot that loaded is a usable one: its FK is finite
        assert np.isfinite(fk_reference(robot, np.zeros(robot.dof))).all()


@given(data=content)
def test_urdf_fuzz(tmp_path, data):
    path = tmp_path / "arm.urdf"
    path.write_bytes(b'<robot name="r">' + data + b"</robot>")
    _one_line_error(lambda: load_urdf(path))


@pytest.mark.parametrize("suffix", [".toml", ".json"])
@given(data=content)
def test_grid_files_fuzz(tmp_path, suffix, data):
    path = tmp_path / f"grid{suffix}"
    path.write_bytes(data)
    _one_line_error(lambda: load_grid(path))


cell = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.sampled_from(["", "a", " 1", "1e300"]),
                 st.floats(-2, 2).map(str))


@given(header=st.sampled_from(["x,y,z", "x,y,z,qw,qx,qy,qz", "x,y", "z,y,x", ""]),
       rows=st.lists(st.lists(cell, min_size=0, max_size=8).map(",".join), max_size=6))
def test_target_tables_fuzz(tmp_path, header, rows):
    path = tmp_path / "t.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    table = _one_line_error(lambda: read_targets(path))
    if table is not None:
        assert np.isfinite(table.positions).all() and len(table.rows) == len(table.positions)


ARGS = st.sampled_from(["--position", "--tool", "--quat", "--rpy", "--param", "--seed", "--tol", "--solver",
                        "--json", "--all", "0.4", "0.1", "0.3", "1e300", "nan", "-1", "mcn=nan", "sn=1e12",
                        "max_nfev=1", "mabc", "analytic", "puma560", "nosuch", "[/bold]"])


@given(command=st.sampled_from(["solve", "fk", "robots"]), args=st.lists(ARGS, max_size=8))
def test_cli_fuzz_exit_status(capsys, command, args):
    try:
        code = main([command, *args])
    except SystemExit as exc:  # argparse's own refusals: exit 2 (or 0 for --help)
        code = exc.code
    out, err = capsys.readouterr()
    assert code in (0, 1, 2), (args, err[-300:])
    assert "Traceback" not in err
    if code == 0 and command == "solve" and "--json" in args and "--all" not in args:
        result = json.loads(out)
        from beekin import load_robot

        robot = load_robot(args[0] if args and not args[0].startswith("-") else "puma560")
        target = [float(v) for v in args[args.index("--position") + 1: args.index("--position") + 4]]
        tool = np.zeros(3)
        if "--tool" in args:
            tool = np.array([float(v) for v in args[args.index("--tool") + 1: args.index("--tool") + 4]])
        pose = fk_reference(robot, np.array(result["q"]))
        error = np.linalg.norm(pose[:3, :3] @ tool + pose[:3, 3] - target)
        assert error == pytest.approx(result["position_error"], abs=1e-9)
        if result["success"]:
            assert error <= 1e-6 + 1e-12


@given(param=st.sampled_from(["nosuch=1", "sn=0", "sn=nan", "max_nfev=abc", "np=1e12"]))
def test_failing_runs_keep_outputs(tmp_path_factory, capsys, param):
    tmp = tmp_path_factory.mktemp("out")
    targets = tmp / "t.csv"
    targets.write_text("x,y,z\n0.4,0.1,0.3\n")
    out = tmp / "res.csv"
    out.write_text("kept\n")
    for command in ("solve-batch", "solve-path"):
        code = main([command, "puma560", "--targets", str(targets), "--out", str(out), "--param", param])
        _, err = capsys.readouterr()
        assert code == 2 and "Traceback" not in err
        assert out.read_text() == "kept\n"


# ---- mutated real files: xacro, MJCF, scenes ----------------------------------------------------

DATA = __import__("pathlib").Path(__file__).parent / "data"
MUTANTS = ["", "1e308", "-1e308", "nan", "inf", "0", "-1", "99999999999999999999", "\"", "'", "<", ">", "/>",
           "&amp;", "&bad;", "${", "}", "$(arg x)", "${1/0}", "xacro:", "<joint", "</body>", "<body>", "=", "\xff",
           "range=\"1 -1\"", "axis=\"0 0 0\"", "[", "]", "{", ",", "\n", "name", "shape", "radius"]


@st.composite
def mutated(draw, text: str):
    """`text` with a few random spans replaced by tokens near the format (numbers, markup, keys)."""
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(text)))
        cut = draw(st.integers(0, 12))
        text = text[:at] + draw(st.sampled_from(MUTANTS) | st.text(string.printable, max_size=4)) + text[at + cut:]
    return text.encode("utf-8", "surrogatepass")


def _usable(robot) -> None:
    """A robot that loaded is a usable one: finite FK at the middle of its limits, by the numpy reference."""
    assert robot.dof >= 1
    assert np.isfinite(fk_reference(robot, 0.5 * (robot.lower + robot.upper))).all()


@given(data=mutated((DATA / "arm.urdf.xacro").read_text()))
def test_xacro_fuzz(tmp_path, data):
    pytest.importorskip("xacro")
    from beekin import load_robot

    path = tmp_path / "arm.urdf.xacro"
    path.write_bytes(data)
    robot = _one_line_error(lambda: load_robot(path, xacro_args={"upper_length": "0.4"}))
    event("loaded" if robot is not None else "refused")
    if robot is not None:
        _usable(robot)


@given(data=st.one_of(mutated((DATA / "collision_arm.xml").read_text()),
                      content.map(lambda b: b'<mujoco model="m"><worldbody>' + b + b"</worldbody></mujoco>")))
def test_mjcf_fuzz(tmp_path, data):
    pytest.importorskip("mujoco")
    from beekin import load_robot

    path = tmp_path / "arm.xml"
    path.write_bytes(data)
    robot = _one_line_error(lambda: load_robot(path))
    event("loaded" if robot is not None else "refused")
    if robot is not None:
        _usable(robot)


SCENE = """margin = 0.01
[[obstacle]]
shape = "box"
center = [0.45, 0.0, 0.62]
size = [0.3, 0.6, 0.04]
rpy = [0, 0, 0.2]
[[obstacle]]
shape = "sphere"
center = [0.3, 0.3, 0.3]
radius = 0.05
name = "ball"
[[obstacle]]
shape = "capsule"
a = [0.2, -0.3, 0.0]
b = [0.2, -0.3, 0.5]
radius = 0.03
[[obstacle]]
shape = "halfspace"
normal = [0, 0, 1]
offset = -0.1
"""


@pytest.mark.parametrize("suffix", [".toml", ".json"])
@given(data=st.one_of(mutated(SCENE), content))
def test_scene_files_fuzz(tmp_path, suffix, data):
    """A scene that loads is usable: the collision-aware solve runs, and a reported success is one
    whose tool point is within the tolerance by the reference FK and whose clearance (recomputed
    from the scene) is at least the margin."""
    import beekin
    from beekin.scene import load_scene

    path = tmp_path / f"scene{suffix}"
    if suffix == ".json" and data.startswith(b"margin"):
        return  # the TOML seed is not JSON: the random bytes cover .json
    path.write_bytes(data)
    scene = _one_line_error(lambda: load_scene(path))
    event("loaded" if scene is not None else "refused")
    if scene is None:
        return
    robot = beekin.load_robot(DATA / "collision_arm.urdf")
    result = _one_line_error(lambda: beekin.solve(robot, [0.55, 0.0, 0.25], seed=0, scene=scene, max_nfev=3000))
    if result is not None and result.success:
        tip = fk_reference(robot, result.q)[:3, 3]
        assert np.linalg.norm(tip - [0.55, 0.0, 0.25]) <= result.tol + 1e-12
        assert result.collision_free and result.min_clearance >= scene.margin - 1e-9


# ---- study and compare: arguments and grid files ---------------------------------------------

def _grid_text(solver, factors, fixed) -> str:
    lines = [f"solver = {json.dumps(solver)}", "[factors]"]
    lines += [f"{k} = [{', '.join(v)}]" for k, v in factors]
    lines += ["[fixed]"] + [f"{k} = {v}" for k, v in fixed]
    return "\n".join(lines) + "\n"


VALUE = st.sampled_from(["1", "2", "5", "10", "0", "-1", "2.5", "nan", "1e12", '"x"', "true", "0.3", "0.6", "[]"])
grid_files = st.one_of(
    st.builds(_grid_text, st.sampled_from(["mabc", "abc", "hybrid", "nosuch", "analytic", "[/bold]"]),
              st.lists(st.tuples(st.sampled_from(["np", "mr", "limit", "sn", "mcn", "cycles", "nosuch"]),
                                 st.lists(VALUE, min_size=0, max_size=2)), max_size=2, unique_by=lambda t: t[0]),
              st.lists(st.tuples(st.sampled_from(["mcn", "cycles", "max_nfev", "np", "time_limit"]),
                                 st.sampled_from(["2", "3", "1e12", "nan", "0", '"x"'])),
                       max_size=2, unique_by=lambda t: t[0])).map(str.encode),
    content)


def _cheap(grid) -> bool:
    """Whether a grid that loaded is small enough to run here (the fuzz must stay seconds long)."""
    if len(grid) > 4:
        return False
    for levels in grid.sets():
        params = grid.params(levels)
        if grid.solver in ("abc", "mabc") and params.get("mcn", 10**6) > 5:
            return False
    return True


def _study_stored_runs_check(db, robot_name="puma560") -> int:
    """Every stored run's target is the protocol's (recomputed by the reference FK) and its error
    a finite number >= 0; returns the number of runs."""
    import sqlite3

    from beekin import load_robot
    from beekin.experiments.runner import draw_targets

    robot = load_robot(robot_name)
    with sqlite3.connect(db) as conn:
        rows = conn.execute("SELECT seed, target_x, target_y, target_z, position_error FROM runs").fetchall()
    for seed, x, y, z, err in rows:
        q, _ = draw_targets(robot, np.array([seed % 2**64], dtype=np.uint64), (0.0, 0.0, 0.0))  # stored signed
        assert np.allclose(fk_reference(robot, q[0])[:3, 3], [x, y, z], atol=1e-9)
        assert np.isfinite(err) and err >= 0
    return len(rows)


@given(grid=grid_files, extra=st.lists(st.sampled_from(["--runs-per-set", "1", "2", "0", "--seed", "-1", "3",
                                                         "--workers", "x", "--json", "--grid"]),  # (not 'paper':
                                       # its 560 sets run for minutes; tests/test_study.py covers it)
                                       max_size=4))
@example(grid=b'solver = "mabc"\n[factors]\nnp = [10, 20]\n[fixed]\nmcn = 3\n', extra=[])  # one that runs
@example(grid=b'solver = "hybrid"\n[factors]\nmr = [0.3]\n[fixed]\ncycles = 2\n', extra=["--runs-per-set", "2"])
def test_study_fuzz(tmp_path_factory, capsys, grid, extra):
    from beekin.experiments.grid import load_grid

    tmp = tmp_path_factory.mktemp("study")
    path = tmp / "grid.toml"
    path.write_bytes(grid)
    loaded = _one_line_error(lambda: load_grid(path))
    if loaded is not None and not _cheap(loaded):
        return  # a valid but large grid would run for long; the contract is what matters here
    db = tmp / "s.db"
    args = ["study", "puma560", "--grid", str(path), "--runs-per-set", "1", "--workers", "1", "--no-progress", *extra]
    try:
        code = main([*args, "--db", str(db)])
    except SystemExit as exc:
        code = exc.code
    _, err = capsys.readouterr()
    event(f"exit {code}")
    assert code in (0, 2), err[-300:]
    assert "Traceback" not in err
    if code == 0:
        assert _study_stored_runs_check(db) >= 1
    # a failing (refused) run on an existing database leaves it byte for byte
    if code == 0:
        before = db.read_bytes()
        try:
            code2 = main(["study", "puma560", "--grid", str(path), "--runs-per-set", "1", "--seed", "7",
                          "--workers", "1", "--no-progress", "--db", str(db)])
        except SystemExit as exc:
            code2 = exc.code
        capsys.readouterr()
        assert code2 == 2 and db.read_bytes() == before  # another seed: refused, untouched


COMPARE_ARGS = st.sampled_from(["--solvers", "mabc", "pso,hs", "ga", "analytic", "nosuch", "mabc,mabc", "",
                                "--budget", "own", "same", "x", "--tool", "0.05", "0", "1e300", "nan", "--seed",
                                "-1", "1", "--runs", "0", "2", "1", "--json"])


@given(args=st.lists(COMPARE_ARGS, max_size=7))
@example(args=["--tool", "0.05", "0", "0"])  # one that runs, with a tool point
def test_compare_fuzz(tmp_path_factory, capsys, args):
    import csv

    from beekin import load_robot

    out = tmp_path_factory.mktemp("cmp")
    kept = out / "results.csv"
    kept.write_text("kept\n")
    base = ["compare", "puma560", "--runs", "2", "--workers", "1", "--solvers", "mabc,hs"]
    try:
        code = main([*base, *args, "--out", str(out)])
    except SystemExit as exc:
        code = exc.code
    _, err = capsys.readouterr()
    event(f"exit {code}")
    assert code in (0, 2), err[-300:]
    assert "Traceback" not in err
    if code != 0:
        assert kept.read_text() == "kept\n"
        return
    robot = load_robot("puma560")
    tool = np.zeros(3)
    if "--tool" in args and len(args) >= args.index("--tool") + 4:
        tool = np.array([float(v) for v in args[args.index("--tool") + 1: args.index("--tool") + 4]])
    with kept.open() as fh:
        rows = list(csv.DictReader(fh))
    assert rows
    for row in rows:  # each stored error is the reference FK's distance of its q to its target
        q = np.array([float(row[f"q_{j + 1}"]) for j in range(robot.dof)])
        pose = fk_reference(robot, q)
        target = np.array([float(row[k]) for k in ("target_x", "target_y", "target_z")])
        error = np.linalg.norm(pose[:3, :3] @ tool + pose[:3, 3] - target)
        assert error == pytest.approx(float(row["position_error"]), abs=1e-9)


# ---- robot files with extreme numbers ----------------------------------------------------------

EXTREME = st.one_of(
    st.sampled_from(["1e155", "-1e155", "1e300", "-1e300", "1.7976931348623157e308", "5e-324", "-5e-324", "1e-300",
                     "1e6", "-1e6", "1000000.0000001", "999999.9999999", "nan", "inf", "-inf", "0", "-0", "1",
                     "3.141592653589793", "99999999999999999999", "1" + "0" * 400, "0x10", "1_000", ""]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(-2.0, 2.0).map(repr))

_EXTREME_URDF = """<robot name="extreme">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tip"/>
  <joint name="mount" type="fixed"><parent link="base"/><child link="l1"/>
    <origin xyz="{0} {1} {2}" rpy="{3} {4} {5}"/></joint>
  <joint name="j1" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 {6}"/><axis xyz="{7} {8} 1"/><limit lower="{9}" upper="{10}" effort="1" velocity="1"/></joint>
  <joint name="j2" type="{kind}"><parent link="l2"/><child link="tip"/>
    <origin xyz="{11} 0 0.3" rpy="0 {12} 0"/><axis xyz="0 1 0"/><limit lower="{13}" upper="{14}" effort="1" velocity="1"/>
    {mimic}</joint>
</robot>"""


def _bounded(robot) -> None:
    """A robot that loaded keeps every limit within the model bounds (1e6 m, 1e6 rad) and has finite
    FK, by the numpy reference and the compiled kernel alike, at its limits and their middle."""
    from beekin import fk
    from beekin.robot.model import MAX_ANGLE, MAX_LENGTH

    assert np.all(robot.lower <= robot.upper)
    assert np.all(np.abs(np.concatenate([robot.lower, robot.upper])) <= max(MAX_ANGLE, MAX_LENGTH))
    for q in (robot.lower, robot.upper, 0.5 * (robot.lower + robot.upper)):
        reference = fk_reference(robot, q)
        assert np.isfinite(reference).all()
        np.testing.assert_allclose(fk(robot, q), reference, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(reference).max()))


# the template's ordinary numbers: origin xyz, rpy, j1's height, axis x and y, limits, j2's x, pitch, limits
_ORDINARY = ["0.1", "0", "0.2", "0", "0", "0.3", "0.3", "0", "0", "-1.5", "1.5", "0.05", "0.2", "-0.5", "0.5"]
# a few of them replaced by extremes: most examples then hold one or two, and some load
extremes = st.lists(st.tuples(st.integers(0, 14), EXTREME), max_size=3)


def _with(ordinary, replaced):
    numbers = list(ordinary)
    for at, value in replaced:
        numbers[at % len(numbers)] = value
    return numbers


@given(replaced=extremes, kind=st.sampled_from(["revolute", "prismatic", "continuous"]),
       mimic=st.one_of(st.just(""), st.tuples(EXTREME, EXTREME).map(
           lambda t: f'<mimic joint="j1" multiplier="{t[0]}" offset="{t[1]}"/>'),
           st.just('<mimic joint="j1" multiplier="-2" offset="0.1"/>')))
def test_urdf_with_extreme_numbers_fuzz(tmp_path, replaced, kind, mimic):
    path = tmp_path / "arm.urdf"
    path.write_text(_EXTREME_URDF.format(*_with(_ORDINARY, replaced), kind=kind, mimic=mimic))
    robot = _one_line_error(lambda: load_urdf(path))
    event("loaded" if robot is not None else "refused")
    if robot is not None:
        _bounded(robot)


_DH_KEYS = ("a", "alpha", "d", "theta", "lower", "upper")


@given(kinds=st.lists(st.sampled_from(["revolute", "prismatic", "continuous"]), min_size=1, max_size=3),
       replaced=st.lists(st.tuples(st.integers(0, 20), EXTREME), max_size=3), unit=st.sampled_from(["rad", "deg"]))
def test_dh_files_with_extreme_numbers_fuzz(tmp_path, kinds, replaced, unit):
    def number(text):  # a text that is no number is written as a TOML string (refused as one)
        return text or '""'

    numbers = _with(["0.3", "0", "0.1", "0", "-1", "1"] * len(kinds) + ["0", "0", "0.5"], replaced)
    lines = [f'angle_unit = "{unit}"']
    for j, kind in enumerate(kinds):
        row = dict(zip(_DH_KEYS, numbers[6 * j: 6 * j + 6]))
        lines += ["[[joints]]"] + [f"{key} = {number(row[key])}" for key in ("a", "alpha", "d", "theta")]
        lines += [f'type = "{kind}"', f"limits = [{number(row['lower'])}, {number(row['upper'])}]"]
    lines += ["[base]", f"xyz = [{', '.join(number(v) for v in numbers[-3:])}]"]
    path = tmp_path / "arm.toml"
    path.write_text("\n".join(lines) + "\n")
    robot = _one_line_error(lambda: load_dh_file(path))
    event("loaded" if robot is not None else "refused")
    if robot is not None:
        _bounded(robot)


# ---- target tables: quoted and repeated columns, cells that need quoting --------------------------

COLUMN_NAMES = st.sampled_from(["X", " y", "Z ", "id", "ID", "id,extra", 'say "hi"', "two\nlines", "label", "a;b",
                                "qw", "row", "[bold]b[/]", ":x:", "note", "\u00e9t\u00e9", "  spaced  "])
ODD_CELL = st.one_of(cell, st.sampled_from(["a,b 0", '5"', "two\nlines", '"', ",", "x,y,z", "\t", "1,5", '"1"']),
                     st.text(string.printable, max_size=5))


@given(names=st.tuples(st.permutations(["x", "y", "z"]), st.lists(COLUMN_NAMES, max_size=4),
                       st.integers(0, 6)).map(lambda t: (list(t[0]) + t[1])[:len(t[0]) + len(t[1]) - (t[2] == 0)]),
       rows=st.lists(st.tuples(st.lists(st.floats(-2, 2).map(repr) | cell, min_size=3, max_size=3),
                               st.lists(ODD_CELL, min_size=5, max_size=5)).map(lambda t: t[0] + t[1]),
                     min_size=1, max_size=5),
       quoting=st.sampled_from([__import__("csv").QUOTE_MINIMAL, __import__("csv").QUOTE_ALL,
                                __import__("csv").QUOTE_NONNUMERIC]))
def test_target_tables_with_quoted_and_repeated_columns_fuzz(tmp_path, names, rows, quoting):
    """A header with quoted names (commas, quotes, newlines), names repeated up to case and spaces,
    and cells that need quoting: either a one-line error (a repeated name is always one, naming it)
    or a table whose other columns come back, through the result writer, under their own names,
    one field per column in every row."""
    import csv

    from beekin.targets_io import write_table

    path = tmp_path / "t.csv"
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle, quoting=quoting)
        writer.writerow(names)
        for row in rows:
            writer.writerow(row[:len(names)])
    clean = [n.strip().lower() for n in names]
    try:
        table = read_targets(path)
    except BeekinError as exc:
        assert "\n" not in str(exc).strip() and len(str(exc)) < 2000
        event("refused: " + str(exc).split(": ", 1)[1][:25])
        return
    assert len(set(clean)) == len(clean), f"a repeated column was read: {names}"
    event("read")
    assert np.isfinite(table.positions).all() and len(table.rows) == len(table.positions)
    if not len(table.rows):
        return
    import pandas as pd

    out = tmp_path / "r.csv"
    frame = pd.DataFrame({"row": table.rows, **{name: values for name, values in table.passthrough.items() if name != "row"}})
    if _one_line_error(lambda: write_table(out, frame)) is None and not out.exists():
        return
    with out.open(newline="") as handle:
        written = list(csv.reader(handle))
    assert written[0] == list(frame.columns)
    assert len(written) == len(frame) + 1 and all(len(line) == len(frame.columns) for line in written)


# ---- scene, robot and pose names with markup: printed as text ---------------------------------------

MARKUP = st.lists(st.sampled_from(["[bold]", "[/]", "[/bold]", "[red]", "[link=http://e.x]", "[/link]", ":x:",
                                   ":smile:", "\x1b[31m", "\x1b]8;;http://e.x\x1b\\", "\x07", "\r", "\n", "[", "]",
                                   "\\[", "a", "b1", "_"]), min_size=1, max_size=4).map("".join)


def _printed_as_text(out: str, names) -> None:
    """No name reached the terminal as markup, an emoji or a control sequence: no escape byte, bell
    or emoji in the output, and each name that holds no newline or control appears literally (as
    the output helper shows it, or quoted)."""
    from beekin.cli.output import plain

    assert "\x1b" not in out and "\x07" not in out and "\u274c" not in out and "\U0001f604" not in out
    for name in names:  # as written, or quoted with its escapes
        assert plain(name) in out or repr(name)[1:-1] in out, (name, out[-2000:])


@given(name=MARKUP)
def test_obstacle_names_with_markup_print_as_text_fuzz(tmp_path, capsys, monkeypatch, name):
    monkeypatch.setenv("COLUMNS", "300")  # one line a row: the name is not wrapped
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps({"obstacle": [{"shape": "sphere", "center": [0.0, 0.0, -1.0], "radius": 0.05,
                                               "name": name}]}))
    code = main(["solve", str(DATA / "collision_arm.urdf"), "--position", "0.55", "0.0", "0.25", "--scene", str(scene),
                 "--param", "max_nfev=3000"])
    out, err = capsys.readouterr()
    assert code in (0, 1, 2) and "Traceback" not in err
    event(f"exit {code}")
    _printed_as_text(out + err, [])
    if code != 2:
        _printed_as_text(out, [name])


@given(robot_name=MARKUP, pose_name=MARKUP)
def test_robot_and_pose_names_with_markup_print_as_text_fuzz(tmp_path, capsys, monkeypatch, robot_name, pose_name):
    monkeypatch.setenv("COLUMNS", "300")
    path = tmp_path / "arm.json"
    path.write_text(json.dumps({"name": robot_name, "joints": [{"a": 0.3, "alpha": 0, "d": 0}, {"a": 0.2, "alpha": 0, "d": 0}],
                                "poses": {pose_name: [0.1, 0.2]}}))
    code = main(["robots", "--show", str(path)])
    out, err = capsys.readouterr()
    assert code in (0, 2) and "Traceback" not in err
    event(f"exit {code}")
    _printed_as_text(out + err, [])
    if code == 0:
        _printed_as_text(out, [robot_name, pose_name])
