"""rliac_data.annotations: pixelwise ground truth (bootstrap, browser annotator, COCO/LabelMe)."""
