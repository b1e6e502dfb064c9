"""rliac_data.ros.registration: the hole fill by hand, distortion against OpenCV's undistortPoints."""

from __future__ import annotations

import numpy as np
import pytest

from rliac_data.camera import Camera
from rliac_data.converters.ensta.read import sibling_camera_info
from rliac_data.errors import ConversionError
from rliac_data.ros.registration import (
    DepthRegistration,
    fill_resampling_holes,
    registered_topic,
    same_intrinsics,
)

K = {"fx": 80.0, "fy": 80.0, "cx": 39.5, "cy": 29.5}
PLAIN = Camera(width=80, height=60, **K)


def test_a_one_pixel_gap_inside_a_surface_is_filled_with_the_mean_of_its_neighbours() -> None:
    d = np.full((7, 7), 2000, np.uint16)
    d[:, 3] = 0  # a column the coarser sampling skipped
    d[3, :] = 0  # and a row: the crossing has only diagonal neighbours
    d[:, 4] = 2030
    out = fill_resampling_holes(d, 1)
    assert (out[1:-1, 1:-1] > 0).all()
    # Row 1, column 3: the 3x3 window holds 2000 x 3 and 2030 x 3 (mean 2015).
    assert out[1, 3] == 2015
    assert out[3, 1] == 2000


def test_holes_beside_an_occlusion_edge_or_wider_than_the_gap_stay_empty() -> None:
    d = np.zeros((5, 9), np.uint16)
    d[:, :3] = 1000  # foreground
    d[:, 4:] = 3000  # background: the 1 px gap lies between two surfaces
    assert (fill_resampling_holes(d, 1)[:, 3] == 0).all()
    wide = np.full((5, 9), 2000, np.uint16)
    wide[:, 3:6] = 0  # a 3 px shadow: no pixel of it has values on both sides within 1 px
    assert (fill_resampling_holes(wide, 1)[:, 3:6] == 0).all()
    # A gap of 2 (a focal length ratio above 2) fills 2 px holes; of the 3 px one only the
    # middle pixel has values within 2 px on both sides.
    two = np.full((5, 9), 2000, np.uint16)
    two[:, 3:5] = 0
    assert (fill_resampling_holes(two, 2)[1:-1, 3:5] == 2000).all()
    assert (fill_resampling_holes(wide, 2)[1:-1, 3:6] == [0, 2000, 0]).all()


def test_registered_topics_and_the_camera_info_beside_a_topic() -> None:
    assert registered_topic("/camera/depth_registered/image_raw")
    assert registered_topic("/camera/camera/aligned_depth_to_color/image_raw")
    assert registered_topic("/k4a/depth_to_rgb/image_raw")
    assert not registered_topic("/camera/depth/image_rect_raw")
    assert sibling_camera_info("/camera/depth/image_rect_raw") == "/camera/depth/camera_info"
    assert (
        sibling_camera_info("/camera/depth/image_raw/compressedDepth")
        == "/camera/depth/camera_info"
    )
    assert same_intrinsics(PLAIN, Camera(width=80, height=60, **K, frame_id="other"))
    assert not same_intrinsics(
        PLAIN, Camera(width=80, height=60, fx=81.0, fy=80.0, cx=39.5, cy=29.5)
    )


def _plane_mm(camera: Camera, distorted: bool) -> np.ndarray:
    """Depth (mm) of the plane z = 2 + 0.4 x (m) as ``camera`` records it.

    With ``distorted`` each pixel's ray is the one OpenCV's undistortPoints
    gives for it (the lens bends it); else the pinhole ray through its centre.
    """
    import cv2

    v, u = np.mgrid[0 : camera.height, 0 : camera.width].astype(np.float64)
    if distorted:
        pts = np.stack([u.ravel(), v.ravel()], axis=-1).reshape(-1, 1, 2)
        xy = cv2.undistortPoints(pts, camera.k, np.asarray(camera.distortion)).reshape(-1, 2)
        x = xy[:, 0].reshape(u.shape)
    else:
        x = (u - camera.cx) / camera.fx
    return np.rint(1000 * 2.0 / (1 - 0.4 * x)).astype(np.uint16)


def test_distorted_depth_is_undistorted_before_it_is_moved() -> None:
    lens = Camera(width=80, height=60, **K, distortion=(-0.25, 0.05, 0.0, 0.0, 0.0))
    recorded = _plane_mm(lens, distorted=True)
    want = _plane_mm(PLAIN, distorted=False)
    got = DepthRegistration(lens, PLAIN, np.eye(4))(recorded).astype(np.int64)
    both = (got > 0) & (want > 0)
    assert both.mean() > 0.9
    err = np.abs(got - want)[both] / want[both]
    assert np.mean(err <= 0.01) >= 0.99
    # Taking the lens for a pinhole misplaces the tilted plane by several per cent at the rim.
    naive = DepthRegistration(PLAIN, PLAIN, np.eye(4))(recorded).astype(np.int64)
    assert np.abs(naive - want)[both].max() / 1000 > 0.03


def test_colour_distortion_is_applied_when_projecting() -> None:
    lens = Camera(width=80, height=60, **K, distortion=(-0.2, 0.0, 0.0, 0.0, 0.0))
    got = DepthRegistration(PLAIN, lens, np.eye(4))(_plane_mm(PLAIN, distorted=False))
    want = _plane_mm(lens, distorted=True)  # what the colour camera, lens and all, sees
    both = (got > 0) & (want > 0)
    err = np.abs(got.astype(np.int64) - want)[both] / want[both]
    assert both.mean() > 0.8 and np.mean(err <= 0.01) >= 0.99


def test_a_fisheye_depth_camera_is_refused_in_one_line() -> None:
    fisheye = Camera(
        width=80, height=60, **K, distortion=(0.1, 0.01, 0.0, 0.0), distortion_model="equidistant"
    )
    with pytest.raises(ConversionError, match=r"distortion model 'equidistant'.*--no-register"):
        DepthRegistration(fisheye, PLAIN, np.eye(4))
