"""Box-proposal generators by name: EdgeBoxes, SegBoxes, selective search, BING.

A generator is a frozen dataclass whose fields are its parameters (so it
pickles to workers, hashes into the proposal cache key and lists its
parameters for provenance) with ``propose(frame) -> Proposals``. OpenCV
objects are built on first use in each process. Register one without
touching the CLI::

    from rliac_eval.boxes import GENERATORS, ProposalGenerator, Proposals

    @GENERATORS.register("mine")
    @dataclass(frozen=True)
    class Mine(ProposalGenerator):
        max_boxes: int = 100
        def propose(self, frame): ...
"""

from __future__ import annotations

import dataclasses
import functools
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from rliac_data import schema
from rliac_data.errors import EvaluationError
from rliac_data.frame import Frame
from rliac_data.mcap.reader import FIELD_TOPICS
from rliac_data.opencv import contrib
from rliac_data.registry import Registry
from rliac_eval.boxes.edges import EdgeDetector, EdgeSettings


@dataclass(frozen=True, eq=False)
class Proposals:
    """Ranked boxes of one frame, best first.

    Attributes:
        boxes: Kx4 float64 (x_min, y_min, x_max, y_max) in px, edges inclusive-exclusive.
        scores: K float64 scores (EdgeBoxes: its edge score h; SegBoxes: the
            segmentation's 1 kept / 0 rejected), or None when the generator
            only ranks (selective search, BING).
        labels: K labels (SegBoxes: the segmentation's candidate label), or None.
    """

    boxes: np.ndarray
    scores: np.ndarray | None = None
    labels: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        boxes = np.asarray(self.boxes, dtype=np.float64).reshape(-1, 4)
        object.__setattr__(self, "boxes", boxes)
        if self.scores is not None:
            scores = np.asarray(self.scores, dtype=np.float64).reshape(-1)
            object.__setattr__(self, "scores", scores)
            if len(scores) != len(boxes):
                msg = f"Expected one score per box, but got {len(scores)} for {len(boxes)}"
                raise EvaluationError(msg)
        if self.labels is not None and len(self.labels) != len(boxes):
            msg = f"Expected one label per box, but got {len(self.labels)} for {len(boxes)}"
            raise EvaluationError(msg)

    def __len__(self) -> int:
        return len(self.boxes)

    def take(self, order: np.ndarray) -> Proposals:
        """The proposals at indices ``order``, in that order."""
        return Proposals(
            self.boxes[order],
            None if self.scores is None else self.scores[order],
            None if self.labels is None else tuple(self.labels[i] for i in order),
        )


class ProposalGenerator(ABC):
    """A box-proposal generator: frame in, ranked boxes out.

    Subclasses are frozen dataclasses (fields = parameters).

    Class attributes:
        name: registry name (set by ``GENERATORS.register``).
        version: bumped when the algorithm changes, so cached proposals of the
            old one are not reused.
        cacheable: worth caching (slow, deterministic).
        code_modules: modules besides its own whose code computes its boxes
            (their source is part of the cache key).
    """

    name: ClassVar[str] = ""
    version: ClassVar[str] = "1"
    cacheable: ClassVar[bool] = True
    code_modules: ClassVar[tuple[str, ...]] = ()

    @abstractmethod
    def propose(self, frame: Frame) -> Proposals:
        """Ranked proposals of ``frame``, best first."""

    @property
    def fields(self) -> tuple[str, ...]:
        """Frame fields ``propose`` reads, so readers decode only those."""
        return ("rgb",)

    def input_topics(self) -> tuple[str, ...]:
        """Topics those fields come from (their files' content hashes key the cache).

        Any field the reader decodes (``rliac_data.mcap.reader.FIELD_TOPICS``)
        may be read; ``saliency`` (every ``/saliency/<method>`` topic) names none.

        Raises:
            EvaluationError: a field the reader does not know.
        """
        unknown = [f for f in self.fields if f not in FIELD_TOPICS]
        if unknown:
            msg = (
                f"proposal generator {self.name or type(self).__name__}: unknown frame fields "
                f"{', '.join(unknown)}; expected some of: {', '.join(FIELD_TOPICS)}"
            )
            raise EvaluationError(msg)
        return tuple(t for f in self.fields for t in FIELD_TOPICS[f])

    def model_files(self) -> tuple[Path, ...]:
        """Files the generator loads (a trained model): their content keys the cache too."""
        return ()

    def check(self, topics: set[str], files: str) -> None:
        """Validate parameters and the dataset's topics once, before any frame.

        Raises:
            EvaluationError: a bad parameter or an input topic the dataset lacks.
        """
        for topic in self.input_topics():
            if topic not in topics:
                msg = f"proposal generator {self.name}: no topic {topic} in {files}"
                raise EvaluationError(msg)

    def get_params(self) -> dict[str, Any]:
        """Parameters by name (nested settings as dicts), for provenance and the cache key."""
        assert dataclasses.is_dataclass(self)
        return dataclasses.asdict(self)

    @classmethod
    def create(cls, **params: Any) -> ProposalGenerator:
        """``cls(**params)``, with unknown parameter names reported as an EvaluationError."""
        names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
        unknown = sorted(set(params) - set(names))
        if unknown:
            msg = (
                f"proposal generator {cls.name or cls.__name__}: unknown parameters "
                f"{', '.join(unknown)}; its parameters are: {', '.join(names) or 'none'}"
            )
            raise EvaluationError(msg)
        return cls(**params)


#: Proposal generators by name.
GENERATORS: Registry[type[ProposalGenerator]] = Registry(
    "proposal generator", error=EvaluationError, group="rliac.generators"
)


def _xywh_to_xyxy(rects: Any) -> np.ndarray:
    boxes = np.asarray(rects, dtype=np.float64).reshape(-1, 4).copy()
    boxes[:, 2:] += boxes[:, :2]
    return boxes


@functools.lru_cache(maxsize=8)
def _edge_boxes(params: tuple[float, ...]) -> Any:
    """One OpenCV EdgeBoxes object per parameter set and process."""
    (alpha, beta, eta, min_score, max_boxes, e_min, e_merge, c_min, aspect, area, gamma, kappa) = (
        params
    )
    return contrib("ximgproc", error=EvaluationError).createEdgeBoxes(
        alpha=alpha,
        beta=beta,
        eta=eta,
        minScore=min_score,
        maxBoxes=int(max_boxes),
        edgeMinMag=e_min,
        edgeMergeThr=e_merge,
        clusterMinMag=c_min,
        maxAspectRatio=aspect,
        minBoxArea=area,
        gamma=gamma,
        kappa=kappa,
    )


@functools.lru_cache(maxsize=8)
def _edge_detector(settings: EdgeSettings) -> EdgeDetector:
    return EdgeDetector(settings)


@GENERATORS.register("edgeboxes")
@dataclass(frozen=True)
class EdgeBoxes(ProposalGenerator):
    """EdgeBoxes (Zitnick & Dollar, ECCV 2014) from OpenCV contrib, with its edge score h.

    Defaults are the paper's (PAPER.md section 5): alpha 0.65, beta 0.7,
    minScore 0.01, 100 boxes. OpenCV and Dollar's toolbox default to beta
    0.75, tuned for proposals at IoU 0.7; the RL-IAC paper and its reference
    code use 0.7 (suppress boxes overlapping a better one by more than IoU
    0.7), which keeps more distinct boxes for the IoU 0.5 of its evaluation.
    The other parameters are OpenCV's defaults. ``min_box_area`` (px^2) is
    meant for 640x480 frames: scale it with the image area on smaller ones.

    Args:
        alpha: step size of the sliding-window search (IoU between neighbouring boxes).
        beta: NMS threshold (IoU) between returned boxes.
        eta: adaptation rate of the NMS threshold.
        min_score: smallest edge score h kept.
        max_boxes: most boxes returned (``--candidates``).
        edge_min_mag: edges weaker than this are dropped.
        edge_merge_thr: orientation tolerance when grouping edges.
        cluster_min_mag: groups weaker than this are dropped.
        max_aspect_ratio: largest box aspect ratio.
        min_box_area: smallest box area (px^2).
        gamma: affinity sensitivity.
        kappa: scale sensitivity.
        edges: how the edge map is made (source and its settings).
    """

    alpha: float = 0.65
    beta: float = 0.7
    eta: float = 1.0
    min_score: float = 0.01
    max_boxes: int = 100
    edge_min_mag: float = 0.1
    edge_merge_thr: float = 0.5
    cluster_min_mag: float = 0.5
    max_aspect_ratio: float = 3.0
    min_box_area: float = 1000.0
    gamma: float = 2.0
    kappa: float = 1.5
    edges: EdgeSettings = field(default_factory=EdgeSettings)

    code_modules: ClassVar[tuple[str, ...]] = ("rliac_eval.boxes.edges",)

    def __post_init__(self) -> None:
        if isinstance(self.edges, dict):  # from get_params() or JSON
            object.__setattr__(self, "edges", EdgeSettings(**self.edges))

    @property
    def fields(self) -> tuple[str, ...]:
        return self.edges.fields

    def model_files(self) -> tuple[Path, ...]:
        return () if self.edges.sed_model is None else (Path(self.edges.sed_model),)

    def check(self, topics: set[str], files: str) -> None:
        contrib("ximgproc", error=EvaluationError)
        super().check(topics, files)
        self.edges.check()
        if self.max_boxes < 1:
            msg = f"Expected edgeboxes max_boxes (--candidates) >= 1, but got {self.max_boxes}"
            raise EvaluationError(msg)
        if not (0 < self.alpha <= 1 and 0 < self.beta <= 1):
            msg = f"Expected alpha and beta in (0, 1], but got {self.alpha} and {self.beta}"
            raise EvaluationError(msg)

    def _params(self) -> tuple[float, ...]:
        return (
            self.alpha,
            self.beta,
            self.eta,
            self.min_score,
            float(self.max_boxes),
            self.edge_min_mag,
            self.edge_merge_thr,
            self.cluster_min_mag,
            self.max_aspect_ratio,
            self.min_box_area,
            self.gamma,
            self.kappa,
        )

    def propose(self, frame: Frame) -> Proposals:
        edges, orientation = _edge_detector(self.edges)(frame)
        return self.from_edges(edges, orientation)

    def from_edges(self, edges: np.ndarray, orientation: np.ndarray) -> Proposals:
        """EdgeBoxes of a thin edge map and its orientation (both HxW float32)."""
        rects, scores = _edge_boxes(self._params()).getBoundingBoxes(edges, orientation)
        boxes = _xywh_to_xyxy(rects)
        h = np.zeros(0) if scores is None or len(boxes) == 0 else np.asarray(scores).reshape(-1)
        return Proposals(boxes, h)


@GENERATORS.register("segboxes")
@dataclass(frozen=True)
class SegBoxes(ProposalGenerator):
    """The SegBoxes of the depth segmentation layer (``/segmentation/boxes``), every candidate.

    Ranked as the segmentation left them, candidates it kept (label
    ``object``) first. Their labels travel with them.
    """

    cacheable: ClassVar[bool] = False  # already stored in the layer

    @property
    def fields(self) -> tuple[str, ...]:
        return ("seg_boxes",)

    def propose(self, frame: Frame) -> Proposals:
        if frame.seg_boxes is None:
            msg = (
                f"frame {frame.name}: no {schema.SEG_BOXES.name}; add the segmentation layer "
                "(rliac-data segment DATASET -o LAYER.mcap) to the dataset files"
            )
            raise EvaluationError(msg)
        kept = sorted(range(len(frame.seg_boxes)), key=lambda i: -frame.seg_boxes[i].score)  # type: ignore[index]
        boxes = [frame.seg_boxes[i] for i in kept]
        return Proposals(
            np.array([b.as_xyxy() for b in boxes]).reshape(-1, 4),
            np.array([b.score for b in boxes]),
            tuple(b.label for b in boxes),
        )


@functools.lru_cache(maxsize=2)
def _selective_search() -> Any:
    return contrib(
        "ximgproc", error=EvaluationError
    ).segmentation.createSelectiveSearchSegmentation()


@functools.lru_cache(maxsize=1)
def _c_srand() -> Any:
    """libc's ``srand``, or None where no C library can be found."""
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("c")
    return None if name is None else ctypes.CDLL(name).srand


@GENERATORS.register("selective-search")
@dataclass(frozen=True)
class SelectiveSearch(ProposalGenerator):
    """OpenCV contrib's selective search (Uijlings et al.), fast mode on a reduced image.

    Boxes come in OpenCV's ranking order (no score); an extra baseline that
    none of the paper's figures has.

    Args:
        scale: image scale before the search (0.5: half size, as is usual
            for speed); boxes are scaled back to the frame (px).
        mode: ``fast`` or ``quality`` (OpenCV's two strategies).
        max_boxes: most boxes kept (``--candidates``).
        seed: seed of the ranking: OpenCV ranks the regions of a search by
            level x C ``rand()``, so ``srand(seed)`` is called before each
            search (through ctypes), which makes a frame's boxes the same
            in every run and process.
    """

    scale: float = 0.5
    mode: str = "fast"
    max_boxes: int = 100
    seed: int = 0

    def check(self, topics: set[str], files: str) -> None:
        contrib("ximgproc", error=EvaluationError)
        super().check(topics, files)
        if self.mode not in ("fast", "quality"):
            msg = f"Expected selective-search mode fast or quality, but got {self.mode!r}"
            raise EvaluationError(msg)
        if not 0 < self.scale <= 1 or self.max_boxes < 1:
            msg = f"Expected selective-search scale in (0, 1] and max_boxes >= 1, but got {self.scale}, {self.max_boxes}"
            raise EvaluationError(msg)

    def propose(self, frame: Frame) -> Proposals:
        import cv2

        bgr = cv2.cvtColor(frame.need("rgb"), cv2.COLOR_RGB2BGR)
        small = cv2.resize(bgr, None, fx=self.scale, fy=self.scale, interpolation=cv2.INTER_AREA)
        search = _selective_search()
        search.setBaseImage(small)
        if self.mode == "fast":
            search.switchToSelectiveSearchFast()
        else:
            search.switchToSelectiveSearchQuality()
        srand = _c_srand()
        if srand is not None:
            srand(self.seed)
        rects = search.process()
        search.clearImages()
        boxes = _xywh_to_xyxy(rects)[: self.max_boxes] / self.scale
        np.minimum(boxes[:, 0::2], frame.width, out=boxes[:, 0::2])
        np.minimum(boxes[:, 1::2], frame.height, out=boxes[:, 1::2])
        return Proposals(boxes)


#: Files of a trained BING model (opencv_contrib modules/saliency/samples/ObjectnessTrainedModel).
BING_FILES = (
    "ObjNessB2W8MAXBGR.idx.yml.gz",
    "ObjNessB2W8MAXBGR.wS1.yml.gz",
    "ObjNessB2W8MAXBGR.wS2.yml.gz",
)


@functools.lru_cache(maxsize=2)
def _bing(model: str) -> Any:
    bing = contrib("saliency", error=EvaluationError).ObjectnessBING_create()
    bing.setTrainingPath(model)
    return bing


@GENERATORS.register("bing")
@dataclass(frozen=True)
class Bing(ProposalGenerator):
    """BING objectness (Cheng et al., CVPR 2014) from OpenCV's saliency module.

    Needs a trained model folder from the user (``--bing-model DIR``). Its
    boxes come best first; the values it returns are not scores, so they are
    not kept. An extra baseline that none of the paper's figures has.

    Args:
        model: folder holding the :data:`BING_FILES`.
        max_boxes: most boxes kept (``--candidates``).
    """

    model: str = ""
    max_boxes: int = 100

    def model_files(self) -> tuple[Path, ...]:
        return tuple(Path(self.model) / f for f in BING_FILES)

    def check(self, topics: set[str], files: str) -> None:
        contrib("saliency", error=EvaluationError)
        super().check(topics, files)
        folder = Path(self.model) if self.model else None
        if folder is None or not folder.is_dir():
            msg = f"bing needs --bing-model DIR, a folder with {', '.join(BING_FILES)} (got {self.model or 'none'})"
            raise EvaluationError(msg)
        missing = [f for f in BING_FILES if not (folder / f).is_file()]
        if missing:
            msg = f"--bing-model {folder}: missing {', '.join(missing)}"
            raise EvaluationError(msg)

    def propose(self, frame: Frame) -> Proposals:
        import cv2

        bgr = cv2.cvtColor(frame.need("rgb"), cv2.COLOR_RGB2BGR)
        ok, found = _bing(self.model).computeSaliency(bgr)
        if not ok:
            msg = f"frame {frame.name}: BING failed (is {self.model} a trained BING model?)"
            raise EvaluationError(msg)
        boxes = np.asarray(found, dtype=np.float64).reshape(-1, 4)[: self.max_boxes]
        return Proposals(boxes)


__all__ = [
    "BING_FILES",
    "GENERATORS",
    "Bing",
    "EdgeBoxes",
    "ProposalGenerator",
    "Proposals",
    "SegBoxes",
    "SelectiveSearch",
]
