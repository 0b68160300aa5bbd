"""Every library robot loads and cites its source; each kind of bad file gives its own error."""

from __future__ import annotations

import copy
from importlib import resources

import numpy as np
import pytest
import yaml

from armgym.dynamics import RobotFileError, library_robots, load_robot
from armgym.dynamics.robot import robot_from_dict

REQUIRED_LIBRARY = {
    "two_link_planar",
    "three_link_planar",
    "anthropomorphic",
    "spherical_wrist",
    "anthropomorphic_spherical_wrist",
    "stanford",
    "puma560",
}


def library_dict(name: str) -> dict:
    return yaml.safe_load((resources.files("armgym.configs") / "robots" / f"{name}.yaml").read_text())


def test_library_is_complete():
    names = set(library_robots())
    assert REQUIRED_LIBRARY <= names
    assert any(load_robot(n).n == 7 for n in names)


def test_every_robot_loads_with_source(robot):
    assert len(robot.source) > 20
    assert robot.n == len(robot.links)
    assert np.all(robot.position_limits[:, 0] < robot.position_limits[:, 1])
    assert np.all(robot.torque_limits > 0) and np.all(robot.velocity_limits > 0)
    for link in robot.links:
        eig = np.linalg.eigvalsh(link.inertia)
        assert eig[0] >= -1e-12 and eig[0] + eig[1] >= eig[2] - 1e-12


def test_load_by_path_equals_by_name(tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump(library_dict("puma560")))
    a, b = load_robot(path), load_robot("puma560")
    assert a.name == b.name and a.n == b.n
    np.testing.assert_array_equal(a.inertia, b.inertia)


def test_unknown_name_lists_library():
    with pytest.raises(FileNotFoundError, match="puma560"):
        load_robot("no_such_robot")


def _corrupt(edit):
    d = copy.deepcopy(library_dict("puma560"))
    edit(d)
    return d


BAD = {
    "unknown top key": (lambda d: d.update(colour="red"), "field 'colour': unknown key"),
    "missing top key": (lambda d: d.pop("source"), "field 'source': missing required key"),
    "unknown link key": (lambda d: d["links"][2].update(lenght=1.0), "link 3, field 'lenght': unknown key"),
    "missing link key": (lambda d: d["links"][1].pop("mass"), "link 2, field 'mass': missing"),
    "wrong com length": (
        lambda d: d["links"][0].update(com=[0, 0]),
        "link 1, field 'com': must be a list of 3",
    ),
    "wrong inertia length": (
        lambda d: d["links"][3].update(inertia=[1, 1, 1]),
        "link 4, field 'inertia': must be a list of 6",
    ),
    "negative mass": (lambda d: d["links"][1].update(mass=-2.0), "link 2, field 'mass': must be in"),
    "not PSD": (
        lambda d: d["links"][1].update(inertia=[1, 1, 1, 2, 0, 0]),
        "link 2, field 'inertia': must be positive semi-definite",
    ),
    "triangle": (
        lambda d: d["links"][1].update(inertia=[0.1, 0.1, 1.0, 0, 0, 0]),
        "link 2, field 'inertia': .*triangle",
    ),
    "string number": (lambda d: d["links"][0].update(a="one"), "link 1, field 'a': must be a number"),
    "nan": (lambda d: d["links"][0].update(d=float("nan")), "link 1, field 'd': must be finite"),
    "bad joint": (lambda d: d["links"][0].update(joint="ball"), "link 1, field 'joint'"),
    "limits order": (
        lambda d: d["links"][4]["limits"].update(position=[1.0, -1.0]),
        "link 5, field 'limits.position'",
    ),
    "zero gear": (
        lambda d: d["links"][4]["motor"].update(gear_ratio=0.0),
        "link 5, field 'motor.gear_ratio'",
    ),
    "unknown motor key": (
        lambda d: d["links"][4]["motor"].update(kt=1.0),
        "link 5, field 'motor.kt': unknown key",
    ),
    "absurd": (lambda d: d["links"][2].update(mass=1e12), "link 3, field 'mass': must be in"),
    "bad convention": (lambda d: d.update(convention="craig"), "field 'convention'"),
    "links not list": (lambda d: d.update(links={}), "field 'links': must be a non-empty list"),
    "bad task space": (lambda d: d.update(task_space=["x", "w"]), "field 'task_space'"),
    "bad singularity": (
        lambda d: d.update(singularities={"wrist": {"parallel_axes": [3, 99]}}),
        "singularities.wrist",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_file_errors_name_file_link_and_field(case, tmp_path):
    edit, pattern = BAD[case]
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump(_corrupt(edit)))
    with pytest.raises(RobotFileError, match=pattern) as err:
        load_robot(path)
    assert str(path) in str(err.value)


def test_yaml_is_read_safely(tmp_path):
    path = tmp_path / "evil.yaml"
    path.write_text("name: !!python/object/apply:os.system ['echo hacked']\n")
    with pytest.raises(RobotFileError, match="not valid YAML"):
        load_robot(path)


def test_robot_from_dict_round_trip():
    m = robot_from_dict(library_dict("panda"), "panda")
    assert m.convention == "modified" and m.n == 7
