"""One validation rule for every entry point (beekin._validate), one seeding scheme, and every option
honoured on every route (batch and path fallbacks included)."""

import json

import numpy as np
import pytest

import beekin
from beekin import _seeding, _validate
from beekin.cli import main
from beekin.orientation import geodesic_angle, matrix_to_quat, quat_to_matrix

from conftest import random_configurations


def rotation_about(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


# ------------------------------------------------------------------ the orientation rule itself
@pytest.mark.parametrize("scale", [1 - 9e-4, 1 + 1e-4, 1 + 9e-4])
def test_quaternion_within_1e_3_of_unit_is_normalised(scale):
    q = np.array([0.3, -0.5, 0.1, 0.8])
    q /= np.linalg.norm(q)
    r = _validate.quaternion_to_matrix(q * scale)
    w, x, y, z = q  # the textbook formula as the independent reference
    expected = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    np.testing.assert_allclose(r, expected, atol=1e-15)


@pytest.mark.parametrize("scale", [1 - 1.1e-3, 1 + 1.1e-3, 2.0, 0.0])
def test_quaternion_beyond_1e_3_is_refused(scale):
    with pytest.raises(beekin.InvalidInputError, match="a unit quaternion .* needs norm 1 .within 0.001"):
        _validate.quaternion_to_matrix(np.array([1.0, 0, 0, 0]) * scale)


def test_nearly_orthonormal_matrix_is_projected_onto_the_nearest_rotation():
    r = rotation_about([1, 2, 3], 0.7)
    noise = 3e-4 * np.random.default_rng(0).standard_normal((3, 3))
    fixed = _validate.as_rotation_matrix(r + noise)
    np.testing.assert_allclose(fixed @ fixed.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(fixed) == pytest.approx(1.0, abs=1e-14)
    assert geodesic_angle(fixed, r) < 1e-3
    # the polar factor is the closest rotation: closer (Frobenius) than the true r to the noisy input
    assert np.linalg.norm(fixed - (r + noise)) <= np.linalg.norm(noise) + 1e-15
    np.testing.assert_array_equal(_validate.as_rotation_matrix(np.eye(3)), np.eye(3))  # exact: unchanged


@pytest.mark.parametrize("matrix, match", [
    (rotation_about([0, 0, 1], 0.3) * 1.002, r"max \|R R\^T - I\| = 0.004"),
    (np.diag([1.0, 1.0, -1.0]), r"det R = -1"),
    (np.zeros((3, 3)), r"is not a rotation matrix"),
])
def test_matrix_beyond_1e_3_or_improper_is_refused(matrix, match):
    with pytest.raises(beekin.InvalidInputError, match=match):
        _validate.as_rotation_matrix(matrix)


@pytest.mark.parametrize("convert, shape, wrong, shape_match, junk_match", [
    (_validate.as_rotation_matrix, (3, 3), (4, 4), r"orientation must have shape \(3, 3\); got shape \(4, 4\)",
     r"orientation \(3, 3\) must be numbers"),
    (_validate.as_rotation_matrices, (2, 3, 3), (3, 3),
     r"orientations must have shape \(m, 3, 3\); got shape \(3, 3\)", r"orientations \(m, 3, 3\) must be numbers"),
    (_validate.quaternion_to_matrix, (4,), (3,), r"quaternion must have shape \(4,\); got shape \(3,\)",
     r"quaternion \(w, x, y, z\) must be numbers"),
    (_validate.quaternions_to_matrices, (2, 4), (2, 3), r"orientations must have shape \(m, 4\); got shape \(2, 3\)",
     r"orientations \(m, 4\) must be numbers"),
    (_validate.rpy_to_matrix, (3,), (4,), r"roll-pitch-yaw must have shape \(3,\); got shape \(4,\)",
     r"roll-pitch-yaw \(3,\) \[rad\] must be numbers"),
    (_validate.rotvec_to_matrix, (3,), (1, 3), r"rotation vector must have shape \(3,\); got shape \(1, 3\)",
     r"rotation vector \(3,\) \[rad\] must be numbers"),
    (_validate.as_pose, (4, 4), (3, 3), r"pose must have shape \(4, 4\); got shape \(3, 3\)",
     r"pose \(4, 4\) must be numbers"),
])
def test_orientation_converters_name_the_shape_the_numbers_and_the_finite_rule(convert, shape, wrong, shape_match,
                                                                              junk_match):
    with pytest.raises(beekin.InvalidInputError, match=shape_match):
        convert(np.ones(wrong))
    with pytest.raises(beekin.InvalidInputError, match=junk_match):
        convert("abc")
    bad = np.zeros(shape)
    bad.flat[-1] = np.nan
    with pytest.raises(beekin.InvalidInputError, match=r"must be finite"):
        convert(bad)


def test_batch_errors_name_the_0_based_row():
    quats = np.tile([1.0, 0, 0, 0], (4, 1))
    quats[2, 0] = 1.01
    with pytest.raises(beekin.InvalidInputError, match=r"orientations row 2 .* has norm 1.01"):
        _validate.as_orientations(quats, 4)
    mats = np.tile(np.eye(3), (3, 1, 1))
    mats[1, 0, 0] = 1.1
    with pytest.raises(beekin.InvalidInputError, match="orientations row 1 is not a rotation matrix"):
        _validate.as_orientations(mats, 3)
    with pytest.raises(beekin.InvalidInputError, match="positions row 1 is"):
        _validate.as_positions([[0.1, 0.2, 0.3], [1e300, 0, 0]])


# ------------------------------------------------------------------ the same rule in every entry point
@pytest.fixture(scope="module")
def rounded_pose(puma):
    """A PUMA pose whose orientation is given as a quaternion rounded to 4 decimals (norm off by up
    to ~1e-4), the rotation it stands for, and the position of the pose."""
    q = random_configurations(puma, 1, seed=3)[0]
    pose = beekin.fk(puma, q)
    quat = np.round(matrix_to_quat(pose[:3, :3]), 4)
    assert 0 < abs(np.linalg.norm(quat) - 1) < 1e-3
    return pose[:3, 3], quat, quat_to_matrix(quat / np.linalg.norm(quat))


def _check_reaches(puma, qs, position, rotation):
    for q in np.atleast_2d(qs):
        reached = beekin.fk(puma, q)
        np.testing.assert_allclose(reached[:3, 3], position, atol=1e-9)
        assert geodesic_angle(reached[:3, :3], rotation) < 1e-9


def test_every_entry_point_accepts_and_normalises_a_rounded_quaternion(puma, rounded_pose):
    position, quat, rotation = rounded_pose
    kwargs = dict(solver="analytic", tol=1e-9, rot_tol=1e-9, seed=0, quat_order="wxyz")
    single = beekin.solve(puma, position, orientation=quat, **kwargs)
    assert single.success
    _check_reaches(puma, single.q, position, rotation)
    batch = beekin.solve_batch(puma, [position, position], [quat, quat], **kwargs)
    assert batch.success.all()
    _check_reaches(puma, batch.q, position, rotation)
    path = beekin.solve_path(puma, [position, position], [quat, quat], **kwargs)
    assert path.ok
    _check_reaches(puma, path.q, position, rotation)
    every = beekin.solve_all(puma, position, orientation=quat, **kwargs)
    assert len(every) >= 2 and all(r.success for r in every)
    _check_reaches(puma, np.array([r.q for r in every]), position, rotation)


def test_every_entry_point_refuses_a_quaternion_beyond_1e_3(puma, rounded_pose):
    position, quat, _ = rounded_pose
    bad = quat / np.linalg.norm(quat) * 1.01
    match = "has norm 1.01.*unit quaternion"
    kwargs = dict(solver="analytic", quat_order="wxyz")
    with pytest.raises(beekin.InvalidInputError, match=match):
        beekin.solve(puma, position, orientation=bad, **kwargs)
    with pytest.raises(beekin.InvalidInputError, match="orientations row 1 .*" + match):
        beekin.solve_batch(puma, [position, position], [quat, bad], **kwargs)
    with pytest.raises(beekin.InvalidInputError, match="orientations row 1 .*" + match):
        beekin.solve_path(puma, [position, position], [quat, bad], **kwargs)
    with pytest.raises(beekin.InvalidInputError, match=match):
        beekin.solve_all(puma, position, orientation=bad, **kwargs)


def test_cli_accepts_a_rounded_quaternion_in_solve_and_solve_batch(puma, rounded_pose, tmp_path, capsys):
    position, quat, rotation = rounded_pose
    args = ["--solver", "analytic", "--tol", "1e-9", "--rot-tol", "1e-9", "--json"]
    assert main(["solve", "puma560", "--position", *map(str, position), "--quat", *map(str, quat), "--quat-order", "wxyz", *args]) == 0
    _check_reaches(puma, json.loads(capsys.readouterr().out)["q"], position, rotation)
    src, out = tmp_path / "t.csv", tmp_path / "r.csv"
    src.write_text("x,y,z,qw,qx,qy,qz\n" + ",".join(repr(float(v)) for v in [*position, *quat]) + "\n"
                   + "0.4,0.1,0.2,0.7071,0,0.7071,0\n")  # a hand-rounded quarter turn about y
    assert main(["solve-batch", "puma560", "--targets", str(src), "--out", str(out), *args]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["skipped_rows"] == 0 and "skipped" not in captured.err
    import pandas as pd

    frame = pd.read_csv(out)
    assert frame["row"].tolist() == [0, 1] and bool(frame["success"][0])
    _check_reaches(puma, frame[list(beekin.load_robot("puma560").joint_names)].to_numpy()[0], position, rotation)


def test_cli_refuses_a_quaternion_beyond_1e_3_in_solve(capsys):
    code = main(["solve", "puma560", "--position", "0.4", "0.1", "0.2", "--quat", "1.01", "0", "0", "0", "--quat-order", "wxyz"])
    err = capsys.readouterr().err
    assert code == 2 and "has norm 1.01" in err and "Traceback" not in err


# ------------------------------------------------------------------ junk inputs: clear BeekinErrors
P = [0.4, 0.1, 0.2]
JUNK = [
    (lambda r: beekin.solve_batch(r, [["a", "b", "c"]]), beekin.InvalidInputError, "positions .* must be numbers"),
    (lambda r: beekin.solve_batch(r, [[0.1, 0.2, 0.3], [0.1, 0.2]]), beekin.InvalidInputError, "must be numbers"),
    (lambda r: beekin.solve_batch(r, [P], orientations=5), beekin.InvalidInputError, r"got shape \(\)"),
    (lambda r: beekin.solve_batch(r, [P], orientations="up"), beekin.InvalidInputError, "must be numbers"),
    (lambda r: beekin.solve_batch(r, [P], workers="2"), beekin.InvalidInputError, "workers must be an integer"),
    (lambda r: beekin.solve_batch(r, [P], q_ref=[0, 0]), beekin.InvalidInputError, "q_ref must have 6 values"),
    (lambda r: beekin.solve_batch(r, [P], posture_weight=-1.0), beekin.InvalidInputError, "posture_weight must be"),
    (lambda r: beekin.solve_batch(r, [[1e300, 0, 0]]), beekin.InvalidInputError, "beyond 1e\\+06 m"),
    (lambda r: beekin.solve_batch(r, [P], seed=-1), beekin.InvalidInputError, "seed must be"),
    (lambda r: beekin.solve_path(r, [P, P], max_step="1"), beekin.InvalidInputError, "max_step must be a positive"),
    (lambda r: beekin.solve_path(r, [P], q0="home"), beekin.InvalidInputError, "q0 .* must be numbers"),
    (lambda r: beekin.solve_path(r, [P], tool=[0, 0, 1e7]), beekin.InvalidInputError, "tool point .* beyond"),
    (lambda r: beekin.solve_all(r, P, distinct_tol="a"), beekin.InvalidParameterError, "distinct_tol .* positive"),
    (lambda r: beekin.solve_all(r, P, attempts=2.5), beekin.InvalidParameterError, "attempts must be an integer"),
    (lambda r: beekin.solve(r, [1e300, 0, 0]), beekin.InvalidInputError, "beyond 1e\\+06 m"),
    (lambda r: beekin.solve(r, ["x", 0, 0]), beekin.InvalidInputError, "target position .* must be numbers"),
    (lambda r: beekin.solve(r, P, tol="1e-6"), beekin.InvalidInputError, "tol must be a finite number >= 0"),
    (lambda r: beekin.solve(r, P, x0=[[0] * 6]), beekin.InvalidInputError, "x0 must have 6 values"),
    (lambda r: beekin.solve(r, P, rpy=[1, 0, 0]), None, None),  # rpy (1, 0, 0) named: valid
    (lambda r: beekin.solve(r, P, orientation=[1, 0, 0]), beekin.InvalidInputError, "could be roll-pitch-yaw"),
    (lambda r: beekin.solve(r, P, solver=5), beekin.InvalidInputError, "solver must be a registry name"),
]


@pytest.mark.parametrize("call, error, match", JUNK)
def test_junk_inputs_raise_clear_beekin_errors(puma, call, error, match):
    if error is None:
        call_ok = call  # the one valid input in the list: must run through
        assert call_ok(puma).q.shape == (6,)
        return
    with pytest.raises(error, match=match) as info:
        call(puma)
    assert isinstance(info.value, beekin.BeekinError)


# ------------------------------------------------------------------ one seeding scheme
def test_solve_equals_solve_batch_row_0_without_a_batch_kernel(puma):
    target = beekin.fk(puma, random_configurations(puma, 1, seed=8)[0])[:3, 3]
    opts = dict(solver="mabc", mcn=15, q_ref=np.full(6, 0.2), posture_weight=0.01, tool=[0, 0, 0.05])
    for seed in (0, 7, 2**40 + 1):
        single = beekin.solve(puma, target, seed=seed, **opts)
        batch = beekin.solve_batch(puma, [target], seed=seed, **opts)
        path = beekin.solve_path(puma, [target], seed=seed, **opts)
        np.testing.assert_array_equal(batch.q[0], single.q)
        np.testing.assert_array_equal(path.q[0], single.q)


def test_solve_equals_solve_batch_row_0_with_the_compiled_batch(puma):
    target = beekin.fk(puma, random_configurations(puma, 1, seed=8)[0])[:3, 3]
    for seed in (0, 7):
        single = beekin.solve(puma, target, seed=seed, max_nfev=300)
        batch = beekin.solve_batch(puma, [target], seed=seed, max_nfev=300)
        np.testing.assert_array_equal(batch.q[0], single.q)


def test_a_generator_seed_is_drawn_once(puma):
    targets = beekin.fk_batch(puma, random_configurations(puma, 3, seed=1))[:, :3, 3]
    a = beekin.solve_batch(puma, targets, solver="mabc", mcn=5, seed=np.random.default_rng(4))
    entropy = _seeding.root_entropy(np.random.default_rng(4))
    b = beekin.solve_batch(puma, targets, solver="mabc", mcn=5, seed=entropy)
    np.testing.assert_array_equal(a.q, b.q)


# ------------------------------------------------------------------ options honoured by the fallbacks
def _posture_options(robot):
    return dict(q_ref=robot.lower + 0.3 * (robot.upper - robot.lower), posture_weight=0.05,
                limit_margin_weight=0.01, tool=[0.0, 0.0, 0.03], orientation_weight=0.5)


def test_batch_and_path_fallbacks_keep_q_ref_weights_and_tool(puma):
    targets = beekin.fk_batch(puma, random_configurations(puma, 3, seed=5))[:, :3, 3]
    opts = _posture_options(puma)
    seeds = _seeding.kernel_seeds(9, len(targets))
    engine = beekin.get_solver("mabc")({"mcn": 15})
    batch = beekin.solve_batch(puma, targets, solver="mabc", mcn=15, seed=9, **opts)
    path = beekin.solve_path(puma, targets, solver="mabc", mcn=15, seed=9, **opts)
    previous = None
    for i, target in enumerate(targets):
        problem = beekin.IKProblem.create(puma, target, **opts)
        np.testing.assert_array_equal(batch.q[i], engine.solve_seeded(problem, int(seeds[i])).q)
        from_path = engine.solve_seeded(problem, int(seeds[i]), x0=previous)
        np.testing.assert_array_equal(path.q[i], from_path.q)
        previous = from_path.q
        # the tool point is honoured: the reported error is the tool point's FK error
        tool_tip = beekin.fk(puma, batch.q[i]) @ np.array([0.0, 0.0, 0.03, 1.0])
        assert batch.position_error[i] == pytest.approx(np.linalg.norm(tool_tip[:3] - target), abs=1e-12)
    plain = beekin.solve_batch(puma, targets, solver="mabc", mcn=15, seed=9, tool=opts["tool"])
    assert not np.array_equal(plain.q, batch.q)  # the secondary terms changed the search


def test_posture_weight_pulls_a_redundant_arm_towards_q_ref():
    panda = beekin.load_robot("panda")
    targets = beekin.fk_batch(panda, random_configurations(panda, 8, seed=6))[:, :3, 3]
    q_ref = 0.5 * (panda.lower + panda.upper) + 0.2
    dist = {}
    for weight in (0.0, 0.1):
        batch = beekin.solve_batch(panda, targets, solver="mabc", mcn=60, seed=1, q_ref=q_ref,
                                   posture_weight=weight, tol=1e-3)
        dist[weight] = np.sqrt(np.mean((batch.q - q_ref) ** 2, axis=1)).mean()
    assert dist[0.1] < 0.7 * dist[0.0], dist


# ------------------------------------------------------------------ CLI: one --seed default
def test_cli_seed_defaults_to_0_everywhere(capsys, tmp_path):
    from beekin.cli import build_parser

    parser = build_parser()
    src = tmp_path / "t.csv"
    src.write_text("x,y,z\n0.4,0.1,0.2\n")
    for argv in (["solve", "puma560", "--position", "0", "0", "0"],
                 ["solve-batch", "puma560", "--targets", str(src)],
                 ["solve-path", "puma560", "--targets", str(src), "--out", str(tmp_path / "o.csv")]):
        assert parser.parse_args(argv).seed == 0
    base = ["solve", "puma560", "--position", "0.4", "0.1", "0.2", "--solver", "mabc", "--param", "mcn=10", "--json"]
    assert main(base) in (0, 1)  # 1 when mcn=10 misses the tolerance
    default = json.loads(capsys.readouterr().out)["q"]
    assert main(base + ["--seed", "0"]) in (0, 1)
    assert json.loads(capsys.readouterr().out)["q"] == default


def test_csv_row_with_more_fields_than_the_header_is_refused(tmp_path):
    from beekin.targets_io import read_targets

    for text, row, fields in (("x,y,z\n0.4,0.1,0.2\n0.4,0.1,0.2,9\n", 1, 4), ("x,y,z\n1,2,3,4,5\n1,2,3\n", 0, 5)):
        path = tmp_path / "t.csv"
        path.write_text(text)
        with pytest.raises(beekin.InvalidInputError, match=f"row {row} has {fields} fields but the header has 3"):
            read_targets(path)


def test_a_quaternion_of_unstated_order_is_refused_everywhere(puma, tmp_path, capsys):
    """ROS and scipy write (x, y, z, w); MuJoCo and the Robotics Toolbox (w, x, y, z): a bare 4-vector
    is never read in a guessed order, on any entry point; stated, both orders reach the same pose."""
    from scipy.spatial.transform import Rotation

    T = beekin.fk(puma, np.array([0.3, -0.5, 0.8, 0.2, 0.4, 0.1]))
    p = T[:3, 3]
    xyzw = Rotation.from_matrix(T[:3, :3]).as_quat()
    match = "order must be stated.*wxyz.*xyzw"
    with pytest.raises(beekin.InvalidInputError, match=match):
        beekin.solve(puma, p, orientation=xyzw)
    with pytest.raises(beekin.InvalidInputError, match=match):
        beekin.IK(puma).solve(p, xyzw)
    with pytest.raises(beekin.InvalidInputError, match=match):
        beekin.solve_all(puma, p, orientation=xyzw, solver="analytic")
    with pytest.raises(beekin.InvalidInputError, match=match):
        beekin.solve_batch(puma, [p, p], [xyzw, xyzw])
    with pytest.raises(beekin.InvalidInputError, match=match):
        beekin.solve_path(puma, [p, p], [xyzw, xyzw])
    assert main(["solve", "puma560", "--position", *map(str, p), "--quat", *map(str, xyzw)]) == 2
    assert "--quat-order" in capsys.readouterr().err
    wxyz = xyzw[[3, 0, 1, 2]]
    a = beekin.solve(puma, p, orientation=xyzw, quat_order="xyzw", solver="analytic", tol=1e-9, rot_tol=1e-9)
    b = beekin.solve(puma, p, orientation=wxyz, quat_order="wxyz", solver="analytic", tol=1e-9, rot_tol=1e-9)
    c = beekin.solve(puma, p, orientation=Rotation.from_quat(xyzw), solver="analytic", tol=1e-9, rot_tol=1e-9)
    assert a.success and b.success and c.success
    np.testing.assert_allclose(a.q, b.q, atol=1e-9)
    np.testing.assert_allclose(a.q, c.q, atol=1e-9)
    assert main(["solve", "puma560", "--position", *map(str, p), "--quat", *map(str, xyzw), "--quat-order", "xyzw",
                 "--solver", "analytic", "--json"]) == 0
    np.testing.assert_allclose(json.loads(capsys.readouterr().out)["q"], a.q, atol=1e-9)
