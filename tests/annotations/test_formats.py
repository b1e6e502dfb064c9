"""Interchange codecs: pixel-for-pixel round trips, pycocotools as the COCO reference, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pycocotools import mask as coco_mask
from pycocotools.coco import COCO

from rliac_data import open_dataset
from rliac_data.annotations.file import AnnotationFile, FrameAnnotation
from rliac_data.annotations.formats import FORMATS, detect
from rliac_data.annotations.formats.coco import polygon_mask
from rliac_data.annotations.formats.labelstudio import decode_brush, encode_brush
from rliac_data.annotations.interchange import export_annotations, import_annotations
from rliac_data.errors import DatasetError
from rliac_data.frame import Box

FORMAT_NAMES = ("coco", "cvat", "labelme", "labelstudio", "png")


def _mask(seed: int, h: int = 240, w: int = 320) -> np.ndarray:
    """Objects with holes, an ignore band and ignore inside an object (255 / 0 / 128)."""
    rng = np.random.default_rng(seed)
    mask = np.zeros((h, w), np.uint8)
    for _ in range(3):
        x, y = int(rng.integers(0, w - 60)), int(rng.integers(20, h - 60))
        mask[y : y + 50, x : x + 55] = 255
        mask[y + 10 : y + 20, x + 10 : x + 25] = 0  # a hole
    mask[:6, :] = 128
    mask[rng.integers(0, h, 40), rng.integers(0, w, 40)] = 128  # ignore specks, some inside
    mask[0:240:7, 300] = 255  # single salient pixels
    return mask


def _file(bare: Path, tmp_path: Path) -> AnnotationFile:
    with open_dataset(bare) as ds:
        names = ds.names[:3]
        ann = AnnotationFile.new(ds, names)
    boxes = [Box(12.5, 30, 80.25, 90, "mug", instance="mug_1"), Box(100, 100, 160, 170, "can")]
    ann.put(ann[names[0]].with_mask(_mask(0), status="done", who="ana", boxes=boxes, area="lab"))
    ann.put(ann[names[1]].with_mask(_mask(1), status="reviewed", who="ben", boxes=[]))
    empty = np.zeros((240, 320), np.uint8)
    ann.put(ann[names[2]].with_mask(empty, status="done", who="ana", boxes=[]))
    ann.save(tmp_path / "ANN.json")
    return ann


@pytest.mark.parametrize("fmt", FORMAT_NAMES)
def test_each_format_round_trips_masks_pixel_for_pixel(
    fmt: str, bare_room: Path, tmp_path: Path
) -> None:
    ann = _file(bare_room, tmp_path)
    out = tmp_path / (
        "out.xml" if fmt == "cvat" else "out.json" if fmt in ("coco", "labelstudio") else "out"
    )
    assert export_annotations(ann, fmt, out) == 3
    assert detect(out).name == fmt
    summary = import_annotations(out, bare_room, tmp_path / "B.json")
    assert summary.added == 3 and summary.format == fmt
    back = AnnotationFile.load(tmp_path / "B.json")
    for name, frame in ann.frames.items():
        got = back[name]
        assert np.array_equal(got.mask(), frame.mask()), (fmt, name)
        assert got.status == "done" and got.history[-1].action == f"import {fmt}"
        if fmt not in ("coco", "png") and frame.boxes == () and (frame.mask() == 255).any():
            # the tool cannot say "no object": no box beside salient pixels reads as not annotated
            assert got.boxes is None
            continue
        assert got.boxes is not None and len(got.boxes) == len(frame.boxes or ())
        for a, b in zip(got.boxes, frame.boxes or (), strict=True):
            assert np.allclose(a.as_xyxy(), b.as_xyxy(), atol=1e-6) and a.label == b.label
            assert a.instance == b.instance
    assert back[ann.held_out()[0]].area == "lab"
    # the same file again changes nothing
    assert import_annotations(out, bare_room, tmp_path / "B.json").unchanged == 3


def test_coco_export_reads_in_pycocotools(bare_room: Path, tmp_path: Path) -> None:
    ann = _file(bare_room, tmp_path)
    export_annotations(ann, "coco", tmp_path / "coco.json")
    coco = COCO(str(tmp_path / "coco.json"))
    for image in coco.dataset["images"]:
        expected = ann[image["rliac_frame"]].mask()
        salient = np.zeros((240, 320), bool)
        ignore = np.zeros((240, 320), bool)
        for a in coco.loadAnns(coco.getAnnIds(imgIds=[image["id"]])):
            m = coco.annToMask(a).astype(bool)
            assert coco_mask.area(coco.annToRLE(a)) == a["area"]
            if a["iscrowd"]:
                ignore |= m
            else:
                salient |= m
        assert np.array_equal(salient, expected == 255) and np.array_equal(ignore, expected == 128)


def test_coco_written_by_pycocotools_with_polygons_is_read(bare_room: Path, tmp_path: Path) -> None:
    with open_dataset(bare_room) as ds:
        name = ds.names[4]
    truth = np.zeros((240, 320), np.uint8, order="F")
    truth[50:90, 60:120] = 1
    encoded = coco_mask.encode(np.asfortranarray(truth))
    encoded["counts"] = encoded["counts"].decode()
    poly = [200.0, 50.0, 260.0, 60.0, 240.0, 120.0, 190.5, 100.25]
    doc = {
        "images": [
            {"id": 7, "file_name": f"{name.split('/')[-1]}.jpg", "width": 320, "height": 240}
        ],
        "categories": [{"id": 3, "name": "cup"}],
        "annotations": [
            {
                "id": 1,
                "image_id": 7,
                "category_id": 3,
                "segmentation": encoded,
                "bbox": [60, 50, 60, 40],
                "iscrowd": 0,
            },
            {
                "id": 2,
                "image_id": 7,
                "category_id": 3,
                "segmentation": [poly],
                "bbox": [190.5, 50, 69.5, 70],
                "iscrowd": 0,
            },
        ],
    }
    (tmp_path / "theirs.json").write_text(json.dumps(doc))
    import_annotations(tmp_path / "theirs.json", bare_room, tmp_path / "A.json")  # by file name
    frame = AnnotationFile.load(tmp_path / "A.json")[name]
    ref_poly = coco_mask.decode(coco_mask.frPyObjects([poly], 240, 320))[:, :, 0].astype(bool)
    assert np.array_equal(frame.mask() == 255, truth.astype(bool) | ref_poly)
    assert [b.label for b in frame.boxes or ()] == ["cup", "cup"]


@settings(max_examples=60, deadline=None)
@given(
    st.integers(4, 50),
    st.integers(4, 50),
    st.lists(st.tuples(st.floats(-4, 54), st.floats(-4, 54)), min_size=3, max_size=8),
)
def test_polygons_fill_as_pycocotools_does(
    h: int, w: int, points: list[tuple[float, float]]
) -> None:
    flat = [round(c, 2) for p in points for c in p]
    if len({(flat[i], flat[i + 1]) for i in range(0, len(flat), 2)}) < len(points):
        return  # repeated vertices: pycocotools divides 0 by 0 there
    ref = coco_mask.decode(coco_mask.frPyObjects([flat], h, w))[:, :, 0].astype(bool)
    assert np.array_equal(polygon_mask(flat, h, w), ref)


def test_label_studio_brush_codec_against_hand_made_stream() -> None:
    mask = np.zeros((3, 4), bool)
    mask[1, 1:3] = True
    flat = decode_brush(encode_brush(mask))
    assert flat.size == 48 and np.array_equal(flat.reshape(3, 4, 4)[:, :, 3] > 0, mask)
    # 8 values of 0: count 8, word size 8, run sizes 3 4 8 16, one repeat chunk of 8 zeros
    bits = (
        f"{8:032b}" + f"{7:05b}" + "0010" + "0011" + "0111" + "1111" + "1" + "00" + "111" + "0" * 8
    )
    bits += "0" * (-len(bits) % 8)
    stream = [int(bits[i : i + 8], 2) for i in range(0, len(bits), 8)]
    assert decode_brush(stream).tolist() == [0] * 8
    with pytest.raises(DatasetError, match="ends early"):
        decode_brush(stream[:5])


def test_another_dataset_wrong_sizes_and_foreign_files_are_refused(
    bare_room: Path, room: Path, tmp_path: Path
) -> None:
    ann = _file(bare_room, tmp_path)
    export_annotations(ann, "cvat", tmp_path / "a.xml")
    text = (tmp_path / "a.xml").read_text()
    (tmp_path / "other.xml").write_text(text.replace(ann.held_out()[0], "hall/hall_9"))
    with pytest.raises(DatasetError, match=r"'hall/hall_9\.png' matches no frame"):
        import_annotations(tmp_path / "other.xml", bare_room, tmp_path / "X.json")
    (tmp_path / "size.xml").write_text(text.replace('width="320"', 'width="640"', 1))
    with pytest.raises(DatasetError, match=r"is 640x240, but .* has 320x240 images"):
        import_annotations(tmp_path / "size.xml", bare_room, tmp_path / "X.json")
    assert not (tmp_path / "X.json").exists()
    (tmp_path / "cut.json").write_text('{"images": [')
    with pytest.raises(DatasetError, match="not a recognised annotation file"):
        import_annotations(tmp_path / "cut.json", bare_room, tmp_path / "X.json")
    with pytest.raises(DatasetError, match="not valid JSON"):
        import_annotations(tmp_path / "cut.json", bare_room, tmp_path / "X.json", format="coco")
    (tmp_path / "a.txt").write_text("hello")
    with pytest.raises(DatasetError, match="not a recognised annotation file"):
        detect(tmp_path / "a.txt")
    # a mask of wrong values in a PNG folder names the file
    export_annotations(ann, "png", tmp_path / "png")
    import cv2

    bad = tmp_path / "png" / f"{ann.held_out()[0]}.png"
    cv2.imwrite(str(bad), np.full((240, 320), 7, np.uint8))
    with pytest.raises(DatasetError, match=r"found \[7\]"):
        import_annotations(tmp_path / "png", bare_room, tmp_path / "X.json")
    with pytest.raises(DatasetError, match="exists; pass --force"):
        export_annotations(ann, "png", tmp_path / "png")
    with pytest.raises(DatasetError, match="annotation format"):
        export_annotations(ann, "yolo", tmp_path / "yolo")
    del room


def test_nothing_annotated_is_replaced_without_force(bare_room: Path, tmp_path: Path) -> None:
    ann = _file(bare_room, tmp_path)
    before = (tmp_path / "ANN.json").read_bytes()
    other = AnnotationFile(ann.dataset)
    name = ann.held_out()[0]
    changed = _mask(0)
    changed[100:110, 100:110] = 255 - changed[100:110, 100:110] // 255 * 255
    other.put(FrameAnnotation(name).with_mask(changed, status="done", who="ben", boxes=[]))
    other.save(tmp_path / "other.json")
    export_annotations(other, "labelstudio", tmp_path / "ls.json")
    with pytest.raises(
        DatasetError, match=r"would change 1 annotated frames: .*\(100 mask pixels\)"
    ):
        import_annotations(tmp_path / "ls.json", bare_room, tmp_path / "ANN.json")
    assert (tmp_path / "ANN.json").read_bytes() == before
    summary = import_annotations(tmp_path / "ls.json", bare_room, tmp_path / "ANN.json", force=True)
    assert list(summary.replaced) == [name] and "100 mask pixels" in summary.line()
    assert np.array_equal(AnnotationFile.load(tmp_path / "ANN.json")[name].mask(), changed)


def test_registry_lists_every_format() -> None:
    assert FORMATS.names() == tuple(sorted(FORMAT_NAMES))
