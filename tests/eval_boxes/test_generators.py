"""Proposal generators, set names and the proposal cache."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
from eval_boxes.box_fixtures import make_frame

from rliac_data.errors import EvaluationError
from rliac_data.frame import Box, Frame
from rliac_eval.boxes import (
    GENERATORS,
    EdgeBoxes,
    EdgeSettings,
    ProposalCache,
    Proposals,
    SegBoxes,
    SelectiveSearch,
    parse_set,
    parse_sets,
)
from rliac_eval.boxes.cache import key_material
from rliac_eval.boxes.generators import Bing
from rliac_eval.metrics import box_iou


def test_registry_lists_the_generators() -> None:
    assert GENERATORS.names() == ("bing", "edgeboxes", "segboxes", "selective-search")
    with pytest.raises(
        EvaluationError, match="unknown parameters alhpa; its parameters are: alpha"
    ):
        EdgeBoxes.create(alhpa=0.6)


def test_edgeboxes_find_the_objects_best_first() -> None:
    frame = make_frame(0)
    assert frame.gt_boxes is not None
    gt = np.array([b.as_xyxy() for b in frame.gt_boxes])
    proposals = EdgeBoxes(min_box_area=200.0, max_boxes=30).propose(frame)
    assert 0 < len(proposals) <= 30
    assert proposals.scores is not None and np.all(np.diff(proposals.scores) <= 0)
    # Boxes lie in the image, and every object is detected (IoU > 0.5) among the 30.
    assert proposals.boxes.min() >= 0 and proposals.boxes[:, 2].max() <= 160
    assert (box_iou(gt, proposals.boxes).max(axis=1) > 0.5).all()
    # The same parameters give the same boxes; the generator pickles to workers.
    again = pickle.loads(pickle.dumps(EdgeBoxes(min_box_area=200.0, max_boxes=30))).propose(frame)
    np.testing.assert_array_equal(again.boxes, proposals.boxes)


def test_edge_sources_all_give_boxes() -> None:
    frame = make_frame(1)
    for source in ("gradient", "rgbd", "canny"):
        gen = EdgeBoxes(min_box_area=200.0, edges=EdgeSettings(source))
        assert len(gen.propose(frame)) > 0, source
    assert EdgeBoxes(edges=EdgeSettings("rgbd")).fields == ("rgb", "depth_mm")
    # Parameters come back as plain dicts and rebuild the same generator.
    params = EdgeBoxes(beta=0.75).get_params()
    assert params["edges"]["source"] == "gradient" and EdgeBoxes(**params) == EdgeBoxes(beta=0.75)


def test_segboxes_keep_every_candidate_kept_ones_first() -> None:
    frame = Frame(
        "s/s_0",
        0,
        width=100,
        height=80,
        seg_boxes=(Box(0, 0, 5, 5, "too_small", 0.0), Box(10, 10, 40, 40, "object", 1.0)),
    )
    got = SegBoxes().propose(frame)
    assert got.labels == ("object", "too_small")
    np.testing.assert_array_equal(got.boxes, [[10, 10, 40, 40], [0, 0, 5, 5]])
    with pytest.raises(EvaluationError, match="rliac-data segment"):
        SegBoxes().propose(Frame("s/s_1", 0, width=10, height=10))


def test_selective_search_is_reproducible_and_in_the_image() -> None:
    frame = make_frame(2)
    gen = SelectiveSearch(max_boxes=50)
    one, two = gen.propose(frame), gen.propose(frame)
    np.testing.assert_array_equal(one.boxes, two.boxes)
    assert 0 < len(one) <= 50 and one.scores is None
    assert one.boxes[:, 2].max() <= 160 and one.boxes[:, 3].max() <= 120
    with pytest.raises(EvaluationError, match="fast or quality"):
        SelectiveSearch(mode="slow").check({"/camera/rgb/image_raw"}, "x.mcap")


def test_bing_needs_a_model_folder(tmp_path: Path) -> None:
    topics = {"/camera/rgb/image_raw"}
    with pytest.raises(EvaluationError, match="bing needs --bing-model DIR"):
        Bing().check(topics, "x.mcap")
    with pytest.raises(EvaluationError, match=r"missing ObjNessB2W8MAXBGR\.idx\.yml\.gz"):
        Bing(model=str(tmp_path)).check(topics, "x.mcap")


def test_inputs_the_dataset_lacks() -> None:
    with pytest.raises(EvaluationError, match=r"segboxes: no topic /segmentation/boxes in x\.mcap"):
        SegBoxes().check({"/camera/rgb/image_raw"}, "x.mcap")


def test_set_names() -> None:
    maps = ["isl", "bms"]
    s = parse_set("eb+isl+sb", maps)
    assert (s.generator, s.saliency, s.segboxes_first) == ("edgeboxes", "isl", True)
    assert s.generators == ("edgeboxes", "segboxes") and s.topic == "/proposals/eb_isl_sb"
    assert parse_set("segboxes", maps).topic == "/proposals/segboxes"
    assert parse_set("ss+bms", maps).generator == "selective-search"
    assert parse_set("selective-search", maps).topic == "/proposals/selective_search"
    with pytest.raises(
        EvaluationError, match="unknown generator 'edgebox'; expected one of: bing, eb"
    ):
        parse_set("edgebox", maps)
    with pytest.raises(EvaluationError, match="unknown saliency map 'dss'; known maps: bms, isl"):
        parse_set("eb+dss", maps)
    with pytest.raises(EvaluationError, match="at most one saliency map"):
        parse_set("eb+isl+bms", maps)
    with pytest.raises(EvaluationError, match="needs a generator other than segboxes and a map"):
        parse_set("eb+sb", maps)
    with pytest.raises(EvaluationError, match="given twice"):
        parse_sets("eb,eb", maps)
    with pytest.raises(EvaluationError, match="at least one set"):
        parse_sets(" , ", maps)


def test_cache_round_trip_and_keys(tmp_path: Path) -> None:
    cache = ProposalCache(tmp_path)
    gen = EdgeBoxes()
    material = key_material(gen, "s/s_0", 5, {"/camera/rgb/image_raw": "abc"})
    assert cache.get(material) is None
    props = Proposals(np.array([[0, 0, 10, 10], [1, 2, 3, 4]]), np.array([0.5, 0.25]))
    cache.put(material, props)
    back = cache.get(material)
    assert back is not None and back.labels is None
    np.testing.assert_array_equal(back.boxes, props.boxes)
    np.testing.assert_array_equal(back.scores, props.scores)  # type: ignore[arg-type]
    # Every ingredient changes the key: parameters, edge settings, frame, inputs.
    others = [
        key_material(EdgeBoxes(beta=0.75), "s/s_0", 5, {"/camera/rgb/image_raw": "abc"}),
        key_material(
            EdgeBoxes(edges=EdgeSettings("canny")), "s/s_0", 5, {"/camera/rgb/image_raw": "abc"}
        ),
        key_material(gen, "s/s_1", 5, {"/camera/rgb/image_raw": "abc"}),
        key_material(gen, "s/s_0", 6, {"/camera/rgb/image_raw": "abc"}),
        key_material(gen, "s/s_0", 5, {"/camera/rgb/image_raw": "abd"}),
    ]
    assert len({cache.key(m) for m in [material, *others]}) == 6
    assert all(cache.get(m) is None for m in others)
    # A corrupt entry, or one whose stored key differs, is recomputed, never trusted.
    cache.path(material).write_bytes(b"not a zip")
    assert cache.get(material) is None
    labelled = Proposals(np.zeros((1, 4)), None, ("object",))
    cache.put(material, labelled)
    got = cache.get(material)
    assert got is not None and got.labels == ("object",) and got.scores is None
    assert cache.hits == 2


def test_a_generator_reads_any_field_the_reader_maps() -> None:
    import dataclasses

    from rliac_data import schema
    from rliac_data.mcap.reader import FIELD_TOPICS
    from rliac_eval.boxes.generators import ProposalGenerator, Proposals

    @dataclasses.dataclass(frozen=True)
    class FromMask(ProposalGenerator):
        wanted: tuple[str, ...] = ("segmentation", "pose_map_camera", "saliency")

        @property
        def fields(self) -> tuple[str, ...]:
            return self.wanted

        def propose(self, frame: Frame) -> Proposals:
            return Proposals(np.zeros((0, 4)))

    gen = FromMask()
    assert gen.input_topics() == (schema.SEG_MASK.name, schema.POSE.name)  # saliency: no one topic
    assert set(FIELD_TOPICS) >= set(gen.fields)
    with pytest.raises(EvaluationError, match=r"no topic /camera/pose in a\.mcap"):
        gen.check({schema.SEG_MASK.name}, "a.mcap")
    with pytest.raises(EvaluationError, match="unknown frame fields colour"):
        FromMask(wanted=("colour",)).input_topics()
