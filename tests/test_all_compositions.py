"""Every robot name ``quadarm robots --all`` lists either builds and stands or is refused in one
line; and the two URDF repairs that made ANYmal C usable (an inertia no rigid body has on a
fixed link, links named like joints) keep the robot's dynamics."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from conftest import robot_system, run_ticks
from quadarm.errors import DescriptionError
from quadarm.robots import urdf_prep as up
from quadarm.robots.registry import load_robot, robot_names


@pytest.mark.parametrize("name", robot_names())
def test_every_listed_robot_stands_or_is_refused_in_one_line(name: str) -> None:
    """4 s standing at home, the arm held: the plant compiles (MuJoCo refused ANYmal C's camera
    inertias), the controller's reduced models build (Pinocchio could not reduce ANYmal C with
    an arm: its links are named like its joints) and the trunk holds its height. The Panda on
    a Go1 or an A1 fell here at 2–3 s (its CoM outside their feet): those are refused now."""
    from quadarm.experiments.common import StandingReference, home_arm
    from quadarm.planning.arm_trajectories import ArmTrajectory

    try:
        _, tu, plant, robot, ctrl = robot_system(name, meshes=False)
    except DescriptionError as exc:  # too heavy an arm for the base: the listing's "refused"
        assert "\n" not in str(exc) and "valid:" in str(exc), str(exc)
        return
    ref = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))
    run_ticks(plant, ctrl, ref, 4.0)
    z = float(plant.ground_truth().p_base_W[2])
    assert abs(z - tu.standing_height_m) < 0.02, f"{name}: trunk at {z:.3f} m"


def test_the_com_rule_refuses_below_its_margin_and_no_listed_robot_is_under_it() -> None:
    """Every listed robot that loads has its CoM at least ``STAND_MARGIN_M`` (0.02 m, the crawl
    goals' margin) inside its feet at home with its rated payload, and the rule refuses some,
    each line saying how far outside (or inside) the CoM lies."""
    from quadarm.robots.registry import STAND_MARGIN_M
    from quadarm.robots.statics import standing_com_margin

    assert STAND_MARGIN_M == 0.02
    refused = []
    for name in robot_names():
        try:
            d = load_robot(name)
        except DescriptionError as exc:
            if "CoM lies" in str(exc):
                refused.append(str(exc))
            continue
        assert standing_com_margin(d, d.rated_payload_kg) >= STAND_MARGIN_M, name
    assert refused, "no listed robot is refused by the CoM rule"
    for line in refused:
        assert re.search(r"CoM lies (\d\.\d{3} m outside|only \d\.\d{3} m inside)", line), line


def _urdf(camera_inertia: str, camera_joint: str = "fixed") -> str:
    """A trunk on a free root with one leg, and a camera hung from it through a massless
    mount by fixed joints (ANYmal C's layout)."""
    return f"""<robot name="r">
  <link name="trunk"><inertial><origin xyz="0.01 0 0"/><mass value="10"/>
    <inertia ixx="0.1" iyy="0.3" izz="0.3" ixy="0.01" ixz="0" iyz="0"/></inertial></link>
  <link name="mount"/>
  <link name="camera"><inertial><origin xyz="0.02 0.01 0" rpy="0.3 0 0.2"/><mass value="0.16"/>
    <inertia {camera_inertia}/></inertial></link>
  <link name="thigh"><inertial><origin xyz="0 0 -0.1"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="mount_joint" type="fixed"><parent link="trunk"/><child link="mount"/>
    <origin xyz="0.3 0 0.1" rpy="0 0.5 0"/></joint>
  <joint name="camera_joint" type="{camera_joint}"><parent link="mount"/><child link="camera"/>
    <origin xyz="0.05 0 0" rpy="0.1 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="hip" type="revolute"><parent link="trunk"/><child link="thigh"/>
    <origin xyz="0 0.1 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/>
  </joint>
</robot>"""


#: ANYmal C's published depth-camera inertia: principal moments 8.7e-6, 6.7e-4, 1.4e-3 kg·m²
IMPOSSIBLE = 'ixx="8.7e-06" iyy="0.000669" izz="0.00137" ixy="0" ixz="0" iyz="0"'


def _bodies(urdf: str) -> tuple[float, np.ndarray, np.ndarray]:
    """Pinocchio's total mass, CoM and joint-space inertia at a pose (free root)."""
    model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    data = model.createData()
    q = pin.neutral(model)
    q[7:] = 0.3
    com = pin.centerOfMass(model, data, q)
    M = pin.crba(model, data, q)
    return float(sum(i.mass for i in model.inertias)), com, M


def test_impossible_fixed_inertia_moves_into_its_body_dynamics_unchanged() -> None:
    text = _urdf(IMPOSSIBLE)
    robot = ET.fromstring(text)
    assert up.impossible_inertia(up.links(robot)["camera"])
    with pytest.raises(ValueError, match="A \\+ B >= C"):
        mujoco.MjModel.from_xml_string(text)
    assert up.fuse_impossible_inertials(robot) == ("camera",)
    fused = ET.tostring(robot, encoding="unicode")
    assert up.links(robot)["camera"].find("inertial") is None
    assert not any(up.impossible_inertia(link) for link in up.links(robot).values())
    mujoco.MjModel.from_xml_string(fused)  # compiles now
    m0, c0, M0 = _bodies(text)
    m1, c1, M1 = _bodies(fused)
    assert m1 == pytest.approx(m0, abs=1e-12)
    np.testing.assert_allclose(c1, c0, atol=1e-12)
    np.testing.assert_allclose(M1, M0, atol=1e-12)


def test_possible_inertias_are_left_alone() -> None:
    text = _urdf('ixx="0.001" iyy="0.001" izz="0.002" ixy="0" ixz="0" iyz="0"')  # a disc
    robot = ET.fromstring(text)
    assert up.fuse_impossible_inertials(robot) == ()
    assert ET.tostring(robot, encoding="unicode") == ET.tostring(
        ET.fromstring(text), encoding="unicode"
    )


def test_impossible_inertia_on_a_moving_link_refused_in_one_line() -> None:
    robot = ET.fromstring(_urdf(IMPOSSIBLE, camera_joint="revolute"))
    with pytest.raises(DescriptionError) as info:
        up.fuse_impossible_inertials(robot)
    assert "'camera'" in str(info.value) and "valid:" in str(info.value)
    assert "\n" not in str(info.value)


#: a leg whose links are named like the joints that move them (ANYmal C's ``LF_HAA`` …)
LEG = """<robot name="r">
  <link name="trunk"><inertial><mass value="10"/>
    <inertia ixx="0.1" iyy="0.3" izz="0.3" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="hip"><inertial><origin xyz="0 0 -0.1"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="shank"><inertial><origin xyz="0 0 -0.1"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="hip" type="revolute"><parent link="trunk"/><child link="hip"/>
    <origin xyz="0 0.1 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="10" velocity="5"/>
  </joint>
  <joint name="knee" type="revolute"><parent link="hip"/><child link="shank"/>
    <origin xyz="0 0 -0.2"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="5"/></joint>
</robot>"""


def test_link_named_like_its_joint_renamed_so_pinocchio_reduces() -> None:
    full = pin.buildModelFromXML(LEG)
    with pytest.raises(ValueError, match="Several frames"):
        pin.buildReducedModel(full, [full.getJointId("hip")], pin.neutral(full))
    robot = ET.fromstring(LEG)
    assert up.link_renames(robot) == {"hip": "hip_link"}
    up.strip(robot)
    assert {link.get("name") for link in robot.findall("link")} == {"trunk", "hip_link", "shank"}
    text = ET.tostring(robot, encoding="unicode")
    full = pin.buildModelFromXML(text)
    reduced = pin.buildReducedModel(full, [full.getJointId("hip")], pin.neutral(full))
    assert reduced.nq == 1  # the knee
    m0, c0, M0 = _bodies(LEG)
    m1, c1, M1 = _bodies(text)
    assert m1 == m0
    np.testing.assert_array_equal(c1, c0)
    np.testing.assert_array_equal(M1, M0)
