"""CAM baseline (PAPER.md section 10): class activation maps of GoogLeNet-CAM.

For an image, the network's ``cam_conv`` maps f_k (after ReLU) and the
weights w_ck of ``cam_fc`` give each class c the map ``CAM_c = sum_k w_ck f_k``
(Zhou et al. 2016). The class scores go through a softmax over the 1000
classes; as in the paper, classes absent from the dataset are disabled (their
probability is set to 0). The saliency is the sum of the class maps weighted
by these probabilities, min-max normalised to [0, 1] at low resolution
(stride 16) and brought to full resolution by the same SEEDS superpixels as
ISL (nearest-centroid rule).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_eval.isl.features.cnn import CNNFeatures
from rliac_eval.isl.superpixels import Superpixels


def read_classes(path: str | Path, n_classes: int = 1000) -> np.ndarray:
    """Class indices present in a dataset, read from a text file.

    One class per line: its ImageNet index (0-based), optionally followed by
    its name; blank lines and ``#`` comments are ignored.
    """
    p = Path(path)
    try:
        lines = p.read_text().splitlines()
    except OSError as err:
        msg = f"Cannot read the classes file {p}: {err}"
        raise EvaluationError(msg) from err
    out = []
    for i, line in enumerate(lines, 1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        head = text.split()[0]
        if not head.isdigit() or not 0 <= int(head) < n_classes:
            msg = f"{p}:{i}: expected a class index in 0..{n_classes - 1}, but got {head!r}"
            raise EvaluationError(msg)
        out.append(int(head))
    if not out:
        msg = f"{p}: no class index found"
        raise EvaluationError(msg)
    return np.unique(np.asarray(out, dtype=np.int64))


class ClassActivationSaliency:
    """CAM saliency maps with absent classes zeroed and superpixel upsampling.

    Args:
        weights: local GoogLeNet-CAM state_dict file (None: random weights, tests only).
        classes: file of present class indices (see :func:`read_classes`), an
            array of indices, or None for all classes.
        superpixels: upsampling; default SEEDS, nearest-centroid rule.
        extractor: the network (default a GoogLeNet-CAM :class:`CNNFeatures`).
    """

    def __init__(
        self,
        weights: str | Path | None = None,
        classes: str | Path | np.ndarray | None = None,
        superpixels: Superpixels | None = None,
        extractor: CNNFeatures | None = None,
    ) -> None:
        self.extractor = extractor if extractor is not None else CNNFeatures(weights=weights)
        self.superpixels = superpixels if superpixels is not None else Superpixels()
        self._classes = classes

    def class_mask(self, n_classes: int) -> np.ndarray:
        """Boolean mask of the enabled classes."""
        mask = np.zeros(n_classes, dtype=bool)
        if self._classes is None:
            mask[:] = True
        elif isinstance(self._classes, np.ndarray):
            mask[self._classes] = True
        else:
            mask[read_classes(self._classes, n_classes)] = True
        return mask

    def lowres(self, rgb: np.ndarray) -> tuple[np.ndarray, int]:
        """(H' x W' float32 CAM saliency in [0, 1], stride px)."""
        import torch

        maps, logits = self.extractor.forward(rgb)
        fc = getattr(self.extractor.network(), "cam_fc", None)
        if fc is None:
            msg = "The CAM baseline needs a network with a 'cam_fc' linear layer"
            raise EvaluationError(msg)
        with torch.inference_mode():
            prob = torch.softmax(logits[0], dim=0)
            prob = prob * torch.from_numpy(self.class_mask(prob.shape[0]))
            weights = prob @ fc.weight  # C: sum_c p_c w_ck
            cam = torch.einsum("k,khw->hw", weights, maps[0]).numpy().astype(np.float32)
        lo, hi = float(cam.min()), float(cam.max())
        cam = (cam - lo) / (hi - lo) if hi > lo else np.zeros_like(cam)
        stride = self.extractor.extract_stride(rgb, cam.shape)
        return cam, stride

    def predict(self, rgb: np.ndarray) -> np.ndarray:
        """HxW float32 CAM saliency in [0, 1] of an RGB image."""
        cam, stride = self.lowres(rgb)
        labels = self.superpixels.segment(rgb)
        return self.superpixels.upsample(cam, labels, stride)


__all__ = ["ClassActivationSaliency", "read_classes"]
