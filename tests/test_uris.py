"""package://, model:// and file:// URIs of robot files: where meshes are looked for, the order, and the
error that names every place looked; example-robot-data's Panda as shipped."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import example_robots_dir

import beekin
from beekin.exceptions import RobotModelError
from beekin.robot.collision import collision_from_urdf, mesh_file_capsule
from beekin.robot.uris import resolve_uri

trimesh = pytest.importorskip("trimesh")

DATA = Path(__file__).parent / "data"
ARM = DATA / "collision_arm.urdf"
FOREARM_CYLINDER = '<origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.035" length="0.3"/>'


@pytest.fixture(autouse=True)
def _no_ros_paths(monkeypatch):
    for name in ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH", "GZ_SIM_RESOURCE_PATH", "IGN_GAZEBO_RESOURCE_PATH",
                 "GAZEBO_MODEL_PATH", "SDF_PATH"):
        monkeypatch.delenv(name, raising=False)


def _forearm_mesh(folder: Path) -> Path:
    """A box mesh [m] along x (the forearm of collision_arm.urdf), written as folder/forearm.stl."""
    folder.mkdir(parents=True, exist_ok=True)
    mesh = trimesh.creation.box(extents=[0.3, 0.08, 0.05])
    mesh.apply_translation([0.15, 0.0, 0.0])
    mesh.export(folder / "forearm.stl")
    return folder / "forearm.stl"


def _arm_with_mesh(path: Path, filename: str) -> Path:
    """collision_arm.urdf with link3's cylinder replaced by the mesh `filename`, written at `path`."""
    text = ARM.read_text()
    assert FOREARM_CYLINDER in text
    text = text.replace(FOREARM_CYLINDER, f'<origin xyz="0 0 0"/><geometry><mesh filename="{filename}"/>')
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def _forearm_capsule(robot) -> np.ndarray:
    geometry = collision_from_urdf(robot)
    (i,) = [k for k, name in enumerate(geometry.names) if name == "link3"]
    return geometry.local[i]


def test_package_uri_found_in_the_robot_files_own_tree(tmp_path):
    """package://my_arm_description/meshes/forearm.stl, the URDF in my_arm_description/urdf/: the same
    capsule as the mesh named by its absolute path, and as the mesh file's own capsule."""
    mesh = _forearm_mesh(tmp_path / "ws" / "my_arm_description" / "meshes")
    urdf = _arm_with_mesh(tmp_path / "ws" / "my_arm_description" / "urdf" / "arm.urdf",
                          "package://my_arm_description/meshes/forearm.stl")
    absolute = _arm_with_mesh(tmp_path / "elsewhere" / "arm.urdf", str(mesh))
    by_uri = _forearm_capsule(beekin.load_robot(urdf))
    by_path = _forearm_capsule(beekin.load_robot(absolute))
    np.testing.assert_array_equal(by_uri, by_path)
    a, b, r = mesh_file_capsule(mesh, [1.0, 1.0, 1.0], "test")
    np.testing.assert_allclose(by_uri, np.concatenate([a, b, [r]]), atol=1e-12)
    # every vertex of the mesh inside the capsule, and the capsule a tight fit
    vertices = trimesh.load(str(mesh)).vertices
    seg = b - a
    t = np.clip((vertices - a) @ seg / (seg @ seg), 0.0, 1.0)
    assert np.linalg.norm(vertices - (a + t[:, None] * seg), axis=1).max() <= r + 1e-9
    assert r < 0.06
    # a folder named after the package beside the file's folder ("meshes" next to "urdf") is found too
    sibling = _arm_with_mesh(tmp_path / "ws" / "my_arm_description" / "urdf" / "arm2.urdf",
                             "package://meshes/forearm.stl")
    np.testing.assert_array_equal(_forearm_capsule(beekin.load_robot(sibling)), by_path)
    # file:// with an absolute path
    file_uri = _arm_with_mesh(tmp_path / "elsewhere" / "arm_file.urdf", f"file://{mesh}")
    np.testing.assert_array_equal(_forearm_capsule(beekin.load_robot(file_uri)), by_path)


def test_unresolved_mesh_names_every_place_looked_and_package_dirs_find_it(tmp_path, monkeypatch):
    mesh = _forearm_mesh(tmp_path / "store" / "far_pkg" / "meshes")
    urdf = _arm_with_mesh(tmp_path / "robot" / "arm.urdf", "package://far_pkg/meshes/forearm.stl")
    ros = tmp_path / "ros_ws" / "src"
    ament = tmp_path / "install"
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(ros))
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(ament))
    robot = beekin.load_robot(urdf)
    with pytest.raises(RobotModelError) as info:
        collision_from_urdf(robot)
    text = str(info.value)
    assert "arm.urdf, line" in text and "'package://far_pkg/meshes/forearm.stl' not found" in text
    for place in (tmp_path / "robot" / "far_pkg" / "meshes" / "forearm.stl",  # the file's own folder tree
                  tmp_path / "far_pkg" / "meshes" / "forearm.stl",
                  ros / "far_pkg" / "meshes" / "forearm.stl",  # ROS_PACKAGE_PATH
                  ament / "share" / "far_pkg" / "meshes" / "forearm.stl"):  # AMENT_PREFIX_PATH
        assert str(place) in text
    assert "--package-dir" in text
    # package_dirs: a folder holding the package, or the package's own folder by name
    expected = np.concatenate(mesh_file_capsule(mesh, [1.0, 1.0, 1.0], "test")[:2] +
                              (np.array([mesh_file_capsule(mesh, [1.0, 1.0, 1.0], "test")[2]]),))
    for dirs in (tmp_path / "store", [str(tmp_path / "store")], {"far_pkg": tmp_path / "store" / "far_pkg"}):
        found = beekin.load_robot(urdf, package_dirs=dirs)
        np.testing.assert_allclose(_forearm_capsule(found), expected, atol=1e-12)
    assert beekin.load_robot(urdf, package_dirs=[tmp_path / "store"]) is beekin.load_robot(
        urdf, package_dirs=[str(tmp_path / "store")])  # one cache entry for the same folders
    # ROS_PACKAGE_PATH and AMENT_PREFIX_PATH are searched
    shutil.copytree(tmp_path / "store" / "far_pkg", ros / "far_pkg")
    np.testing.assert_allclose(_forearm_capsule(beekin.load_robot(urdf)), expected, atol=1e-12)
    shutil.rmtree(ros)
    shutil.copytree(tmp_path / "store" / "far_pkg", ament / "share" / "far_pkg")
    np.testing.assert_allclose(_forearm_capsule(beekin.load_robot(urdf)), expected, atol=1e-12)


def test_relative_meshes_of_urdf_and_xacro_files_come_from_their_folder_whatever_the_working_directory(
        tmp_path, monkeypatch):
    """The same arm as .urdf and as .urdf.xacro, mesh meshes/forearm.stl, loaded by a relative path and
    its collision shapes built after the working directory changed: the file's own mesh, never a
    mesh of the same relative name under the working directory (a larger decoy there)."""
    pytest.importorskip("xacro")
    mesh = _forearm_mesh(tmp_path / "robot" / "meshes")
    a, b, r = mesh_file_capsule(mesh, [1.0, 1.0, 1.0], "test")
    expected = np.concatenate([a, b, [r]])
    for decoy in (tmp_path / "elsewhere" / "robot" / "meshes", tmp_path / "elsewhere" / "meshes"):
        decoy.mkdir(parents=True)
        trimesh.creation.box(extents=[0.6, 0.4, 0.4]).export(decoy / "forearm.stl")
    urdf = _arm_with_mesh(tmp_path / "robot" / "arm.urdf", "meshes/forearm.stl")
    xacro = tmp_path / "robot" / "arm.urdf.xacro"
    xacro.write_text(urdf.read_text())
    monkeypatch.chdir(tmp_path)
    robots = [beekin.load_robot("robot/arm.urdf"), beekin.load_robot("robot/arm.urdf.xacro")]
    monkeypatch.chdir(tmp_path / "elsewhere")
    for robot in robots + [beekin.load_robot(urdf), beekin.load_robot(xacro)]:
        np.testing.assert_allclose(_forearm_capsule(robot), expected, atol=1e-12)


def test_lookup_order_the_file_tree_first(tmp_path, monkeypatch):
    near = tmp_path / "pkg" / "m.stl"
    far = tmp_path / "other" / "pkg" / "m.stl"
    for f in (near, far):
        f.parent.mkdir(parents=True)
        f.write_text("solid x\nendsolid x\n")
    (tmp_path / "pkg" / "robot.urdf").write_text("<robot/>")
    assert resolve_uri("package://pkg/m.stl", tmp_path / "pkg", [tmp_path / "other"]) == near.resolve()
    assert resolve_uri("package://pkg/m.stl", None, [tmp_path / "other"]) == far
    monkeypatch.setenv("GAZEBO_MODEL_PATH", str(tmp_path / "other"))
    assert resolve_uri("model://pkg/m.stl", None) == far  # Gazebo's paths for model:// only
    with pytest.raises(RobotModelError, match="not found"):
        resolve_uri("package://pkg/m.stl", None)
    with pytest.raises(RobotModelError, match="unsupported URI scheme"):
        resolve_uri("https://example.org/m.stl", tmp_path)
    with pytest.raises(RobotModelError, match="package_dirs apply to URDF"):
        beekin.load_robot("puma560", package_dirs=[tmp_path])


def test_cli_package_dir_gives_the_meshes(tmp_path, capsys):
    from beekin.cli import main

    _forearm_mesh(tmp_path / "store" / "far_pkg" / "meshes")
    urdf = _arm_with_mesh(tmp_path / "robot" / "arm.urdf", "package://far_pkg/meshes/forearm.stl")
    args = ["solve", str(urdf), "--position", "0.45", "0.1", "0.5", "--self-collision", "--json"]
    assert main(args) == 2
    assert "--package-dir" in capsys.readouterr().err
    assert main(args + ["--package-dir", str(tmp_path / "nothing"), "--package-dir", str(tmp_path / "store")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] and out["collision_free"]


def test_example_robot_data_panda_as_shipped_self_collision():
    """example-robot-data's panda.urdf names its meshes package://example-robot-data/robots/...: they
    are found in the file's own tree, and a solve with self_collision runs."""
    path = example_robots_dir() / "panda_description" / "urdf" / "panda.urdf"
    assert "package://example-robot-data/" in path.read_text()
    robot = beekin.load_robot(f"{path}:panda_link0:panda_link8")
    geometry = collision_from_urdf(robot)
    mesh = example_robots_dir() / "panda_description" / "meshes" / "collision" / "link3.stl"
    a, b, r = mesh_file_capsule(mesh, [1.0, 1.0, 1.0], "test")
    (i,) = [k for k, name in enumerate(geometry.names) if name == "panda_link3"]
    np.testing.assert_allclose(geometry.local[i], np.concatenate([a, b, [r]]), atol=1e-12)
    assert set(geometry.names) >= {f"panda_link{k}" for k in range(8)}
    # with the pairs the shipped SRDF disables (capsules of neighbouring links overlap)
    geometry = collision_from_urdf(robot, srdf=example_robots_dir() / "panda_description" / "srdf" / "panda.srdf")
    pose = beekin.fk(robot, [0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.7])
    result = beekin.solve(robot, pose[:3, 3], geometry=geometry, self_collision=True, seed=1)
    assert result.success and result.collision_free
