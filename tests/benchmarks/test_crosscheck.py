"""pybullet as the outside witness: every library robot agrees; a wrong model does not."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from armgym.dynamics import library_robots, load_robot, to_urdf

pytest.importorskip("pybullet")
from armgym.benchmarks.crosscheck import TOLERANCES, crosscheck


@pytest.mark.parametrize("name", library_robots())
def test_every_robot_agrees_with_pybullet(name):
    rows = crosscheck(load_robot(name), states=8, seed=1, steps=150)
    assert {r.quantity for r in rows} == set(TOLERANCES)
    for r in rows:
        assert r.passed, r


def test_wrong_com_fails_the_crosscheck():
    model = load_robot("puma560")
    links = list(model.links)
    links[1] = dataclasses.replace(links[1], com=links[1].com + np.array([0.05, 0.0, 0.0]))
    wrong = model.replace(links=tuple(links))
    rows = {r.quantity: r for r in crosscheck(wrong, states=4, steps=50, urdf_model=model)}
    assert not rows["mass matrix"].passed
    assert not rows["inverse dynamics"].passed
    assert not rows["trajectory"].passed
    assert rows["link poses"].passed and rows["jacobian"].passed  # kinematics unchanged


def test_urdf_is_well_formed_and_escapes_names():
    model = load_robot("panda").replace(name="arm_a_b")
    root = ET.fromstring(to_urdf(model.replace(source='uses <tags> & "quotes" -- here')))
    assert root.tag == "robot"
    assert [j.get("type") for j in root.iter("joint")] == ["revolute"] * 7 + ["fixed"]
    masses = [float(m.get("value")) for m in root.iter("mass")]
    assert np.isclose(sum(masses), sum(lk.mass + lk.motor_mass for lk in model.links))
