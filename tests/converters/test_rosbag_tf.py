"""The tf buffer against hand-computed chains, interpolation and message input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

from rliac_data.geometry import from_quaternion, make_transform
from rliac_data.ros.tf import TfBuffer, TfLookupError


def rot_z(deg: float) -> np.ndarray:
    return Rotation.from_euler("z", deg, degrees=True).as_matrix()


def test_chain_map_odom_base_camera_hand_computed() -> None:
    tf = TfBuffer()
    # map -> odom: translate (1, 0, 0); odom -> base: rotate 90 deg about z, translate (0, 2, 0)
    tf.add_transform("map", "odom", 0, make_transform(np.eye(3), [1.0, 0.0, 0.0]))
    tf.add_transform("/odom", "base_link", 0, make_transform(rot_z(90), [0.0, 2.0, 0.0]))
    tf.add_transform(
        "base_link", "camera", 0, make_transform(np.eye(3), [0.5, 0.0, 1.0]), static=True
    )
    t = tf.lookup("map", "camera", 0)
    # camera origin: base (0.5, 0, 1) -> rotated (0, 0.5, 1) -> +(0, 2, 0) -> +(1, 0, 0)
    np.testing.assert_allclose(t[:3, 3], [1.0, 2.5, 1.0], atol=1e-12)
    np.testing.assert_allclose(t[:3, :3], rot_z(90), atol=1e-12)
    # The inverse direction and a sibling-branch lookup.
    np.testing.assert_allclose(tf.lookup("camera", "map", 0) @ t, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(tf.lookup("odom", "odom", 0), np.eye(4))


def test_linear_translation_and_slerp_rotation_between_samples() -> None:
    tf = TfBuffer()
    tf.add_transform("map", "base_link", 1_000, make_transform(rot_z(0), [0.0, 0.0, 0.0]))
    tf.add_transform("map", "base_link", 3_000, make_transform(rot_z(90), [2.0, 4.0, 0.0]))
    t = tf.lookup("map", "base_link", 1_500)
    np.testing.assert_allclose(t[:3, 3], [0.5, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(t[:3, :3], rot_z(22.5), atol=1e-12)
    np.testing.assert_allclose(tf.lookup("map", "base_link", 3_000)[:3, 3], [2.0, 4.0, 0.0])


def test_out_of_order_samples_are_sorted_and_static_is_timeless() -> None:
    tf = TfBuffer()
    tf.add_transform("map", "base_link", 2_000, make_transform(np.eye(3), [2.0, 0.0, 0.0]))
    tf.add_transform("map", "base_link", 0, make_transform(np.eye(3), [0.0, 0.0, 0.0]))
    tf.add_transform("base_link", "cam", 5, make_transform(np.eye(3), [0.0, 0.0, 1.0]), static=True)
    np.testing.assert_allclose(tf.lookup("map", "cam", 500)[:3, 3], [0.5, 0.0, 1.0])
    assert tf.latest_stamp_ns() == 2_000


def test_chain_latest_is_the_oldest_newest_sample_on_the_chain() -> None:
    tf = TfBuffer()
    assert tf.chain_latest_ns("map", "camera") is None
    tf.add_transform("base_link", "camera", 0, np.eye(4), static=True)
    assert tf.chain_latest_ns("base_link", "camera") == 2**63 - 1
    tf.add_transform("map", "odom", 900, np.eye(4))
    tf.add_transform("odom", "base_link", 500, np.eye(4))
    tf.add_transform("world", "gps", 10_000, np.eye(4))  # off the chain: ignored
    assert tf.chain_latest_ns("map", "camera") == 500
    tf.add_transform("odom", "base_link", 1_200, np.eye(4))
    assert tf.chain_latest_ns("map", "camera") == 900


def test_extrapolation_and_unconnected_frames_fail_with_a_clear_message() -> None:
    tf = TfBuffer()
    tf.add_transform("map", "base_link", 1_000, np.eye(4))
    tf.add_transform("map", "base_link", 2_000, np.eye(4))
    tf.add_transform("world", "other", 0, np.eye(4), static=True)
    with pytest.raises(TfLookupError, match="extrapolate"):
        tf.lookup("map", "base_link", 2_001)
    with pytest.raises(TfLookupError, match="No tf chain"):
        tf.lookup("map", "other", 1_500)
    assert not tf.can_transform("map", "other")
    tolerant = TfBuffer(max_extrapolation_ns=10)
    tolerant.add_transform("map", "base_link", 1_000, make_transform(np.eye(3), [1.0, 0, 0]))
    tolerant.add_transform("map", "base_link", 2_000, make_transform(np.eye(3), [2.0, 0, 0]))
    np.testing.assert_allclose(tolerant.lookup("map", "base_link", 2_010)[:3, 3], [2.0, 0, 0])


@pytest.mark.parametrize("msgtype", ["tf2_msgs/msg/TFMessage", "tf/msg/tfMessage"])
def test_tf_messages_ros1_roundtrip(msgtype: str) -> None:
    from rosbags.typesys import get_types_from_msg

    ts = get_typestore(Stores.ROS1_NOETIC)
    # Noetic's store lacks both tf message types: register the (identical) definition.
    ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", msgtype))
    m = ts.types
    time = m["builtin_interfaces/msg/Time"]
    q = Rotation.from_euler("xyz", [0.1, -0.2, 0.3]).as_quat()
    stamped = m["geometry_msgs/msg/TransformStamped"](
        header=m["std_msgs/msg/Header"](seq=0, stamp=time(sec=12, nanosec=5), frame_id="/map"),
        child_frame_id="/base_link",
        transform=m["geometry_msgs/msg/Transform"](
            translation=m["geometry_msgs/msg/Vector3"](x=1.0, y=2.0, z=3.0),
            rotation=m["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
        ),
    )
    raw = ts.serialize_ros1(m[msgtype](transforms=[stamped]), msgtype)
    tf = TfBuffer()
    assert tf.add_message(ts.deserialize_ros1(raw, msgtype)) == 1
    expected = from_quaternion(np.array([1.0, 2.0, 3.0]), q)
    np.testing.assert_allclose(tf.lookup("map", "base_link", 12_000_000_005), expected, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6),
    st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6),
    st.floats(0.0, 1.0),
)
def test_chain_matches_composed_interpolation(a: list[float], b: list[float], s: float) -> None:
    """Lookup through a static edge equals interpolating the dynamic edge, then composing."""
    t0 = make_transform(Rotation.from_rotvec(a[:3]).as_matrix(), a[3:])
    t1 = make_transform(Rotation.from_rotvec(b[:3]).as_matrix(), b[3:])
    static = make_transform(rot_z(30), [0.1, 0.0, 0.9])
    tf = TfBuffer()
    tf.add_transform("map", "base_link", 0, t0)
    tf.add_transform("map", "base_link", 1_000_000, t1)
    tf.add_transform("base_link", "camera", 0, static, static=True)
    q = round(s * 1_000_000)
    from rliac_data.geometry import interpolate

    expected = interpolate(np.array([0, 1_000_000]), np.stack([t0, t1]), np.array([q]))[0] @ static
    np.testing.assert_allclose(tf.lookup("map", "camera", q), expected, atol=1e-9)
