"""Every field of a robot file corrupted in turn gives an error naming file, link and field (or,
where the corrupted value is still legal, a robot that loads)."""

from __future__ import annotations

import copy
from importlib import resources

import pytest
import yaml

from armgym.dynamics import RobotFileError, load_robot

BASE = yaml.safe_load((resources.files("armgym.configs") / "robots" / "puma560.yaml").read_text())
FIELDS = [
    "a",
    "alpha",
    "d",
    "theta",
    "mass",
    "com",
    "inertia",
    "motor.mass",
    "motor.inertia",
    "motor.gear_ratio",
    "friction.viscous",
    "friction.coulomb",
    "limits.position",
    "limits.velocity",
    "limits.torque",
]
CORRUPTIONS = ["missing", "string", "nan", "negative", "huge"]
# fields where a negative number is legal
SIGNED = {"a", "alpha", "d", "theta", "com", "limits.position"}
OPTIONAL = {"motor.mass", "motor.inertia", "motor.gear_ratio", "friction.viscous", "friction.coulomb"}


def corrupt(value, how):
    if how == "string":
        return "oops"
    if how == "nan":
        return [float("nan")] * len(value) if isinstance(value, list) else float("nan")
    if how == "negative":
        return [-abs(v) - 1.0 for v in value] if isinstance(value, list) else -abs(value) - 1.0
    return [1e9] * len(value) if isinstance(value, list) else 1e9


@pytest.mark.parametrize("how", CORRUPTIONS)
@pytest.mark.parametrize("field", FIELDS)
def test_corrupted_field(field, how, tmp_path):
    data = copy.deepcopy(BASE)
    link = data["links"][2]
    parent, _, key = field.rpartition(".")
    holder = link[parent] if parent else link
    if how == "missing":
        del holder[key]
    else:
        holder[key] = corrupt(holder[key], how)
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data))
    legal = (how == "missing" and field in OPTIONAL) or (
        how == "negative" and field in SIGNED and field != "limits.position"
    )
    if how == "negative" and field == "limits.position":
        legal = True  # [-a - 1, -b - 1] keeps lower < upper only if it was; checked below
        data_pos = holder[key]
        legal = data_pos[0] < data_pos[1]
    if legal:
        load_robot(path)
        return
    with pytest.raises(RobotFileError) as err:
        load_robot(path)
    msg = str(err.value)
    assert str(path) in msg and "link 3" in msg and key in msg, msg
