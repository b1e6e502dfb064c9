"""The unified schema: topic names, message types, label values, metadata keys.

This module is the single source of truth; ``docs/schema.md`` shows the same
tables (a test keeps them equal) and every reader and writer imports its
strings from here.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

#: Version of the unified schema written into every file's metadata.
SCHEMA_VERSION = "1.0"

# MCAP container settings (DESIGN.md "The unified MCAP file").
PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
CHUNK_SIZE_BYTES = 4 * 1024 * 1024
COMPRESSION = "zstd"

# tf frame names.
MAP_FRAME = "map"
ODOM_FRAME = "odom"
BASE_FRAME = "base_link"
CAMERA_FRAME = "camera_rgb_optical_frame"

# Image encodings.
RGB_ENCODING = "rgb8"
DEPTH_ENCODING = "16UC1"
MASK_ENCODING = "mono8"
DEPTH_UNIT = "mm"

# Depth segmentation labels (the reference code's encoding).
SALIENT = 255
NOT_SALIENT = 0
UNDETERMINED = 125
UNAVAILABLE = 75

# Ground-truth saliency labels.
GT_SALIENT = 255
GT_NOT_SALIENT = 0
GT_IGNORE = 128


@dataclass(frozen=True)
class Topic:
    """A topic of the unified schema.

    Attributes:
        name: topic name.
        msgtype: ROS 2 message type (``pkg/msg/Type``).
        content: what it holds, one line.
        latched: written with transient_local durability and depth 1.
    """

    name: str
    msgtype: str
    content: str
    latched: bool = False


RGB = Topic("/camera/rgb/image_raw", "sensor_msgs/msg/Image", "colour frame, rgb8, lossless")
DEPTH = Topic(
    "/camera/depth_registered/image_raw",
    "sensor_msgs/msg/Image",
    "depth in mm registered to rgb, 16UC1, 0 = no reading",
)
CAMERA_INFO = Topic(
    "/camera/rgb/camera_info", "sensor_msgs/msg/CameraInfo", "intrinsics (d, k, r, p), per frame"
)
TF = Topic("/tf", "tf2_msgs/msg/TFMessage", "map -> base_link at each frame")
TF_STATIC = Topic(
    "/tf_static",
    "tf2_msgs/msg/TFMessage",
    "base_link -> camera optical frame; one merged message",
    latched=True,
)
POSE = Topic("/camera/pose", "geometry_msgs/msg/PoseStamped", "camera optical frame in map")
MAP = Topic("/map", "nav_msgs/msg/OccupancyGrid", "-1 unknown, 0 free, 100 occupied", latched=True)
FRAME = Topic("/frame", "std_msgs/msg/String", "the stable frame name, e.g. desk_1/desk_1_17")
AREA = Topic("/frame/area", "std_msgs/msg/String", "area of the building, where known")
GT_SALIENCY = Topic(
    "/ground_truth/saliency",
    "sensor_msgs/msg/Image",
    "mono8: 255 salient, 0 not salient, 128 ignore",
)
GT_BOXES = Topic(
    "/ground_truth/boxes", "vision_msgs/msg/Detection2DArray", "object boxes with class"
)
GT_BOXES_ANNOTATIONS = Topic(
    "/ground_truth/boxes/annotations",
    "foxglove_msgs/msg/ImageAnnotations",
    "display mirror of /ground_truth/boxes",
)
SEG_MASK = Topic(
    "/segmentation/mask",
    "sensor_msgs/msg/Image",
    "mono8 depth segmentation: 255 salient, 0 not, 125 undetermined, 75 unavailable",
)
SEG_BOXES = Topic(
    "/segmentation/boxes", "vision_msgs/msg/Detection2DArray", "SegBoxes with their label"
)
SEG_BOXES_ANNOTATIONS = Topic(
    "/segmentation/boxes/annotations",
    "foxglove_msgs/msg/ImageAnnotations",
    "display mirror of /segmentation/boxes",
)
SALIENCY_PREFIX = "/saliency/"
SALIENCY_MSGTYPE = "sensor_msgs/msg/Image"

#: Every fixed topic, in the order of docs/schema.md.
TOPICS: tuple[Topic, ...] = (
    RGB,
    DEPTH,
    CAMERA_INFO,
    TF,
    TF_STATIC,
    POSE,
    MAP,
    FRAME,
    AREA,
    GT_SALIENCY,
    GT_BOXES,
    GT_BOXES_ANNOTATIONS,
    SEG_MASK,
    SEG_BOXES,
    SEG_BOXES_ANNOTATIONS,
)


def saliency_topic(method: str) -> Topic:
    """The topic holding method ``method``'s saliency maps (mono8, 0..255)."""
    if not method or "/" in method:
        msg = f"Expected a method name without '/', but got {method!r}"
        raise ValueError(msg)
    return Topic(SALIENCY_PREFIX + method, SALIENCY_MSGTYPE, f"saliency map of {method}, 0..255")


PROPOSALS_PREFIX = "/proposals/"
BOXES_MSGTYPE = "vision_msgs/msg/Detection2DArray"
ANNOTATIONS_SUFFIX = "/annotations"
ANNOTATIONS_MSGTYPE = "foxglove_msgs/msg/ImageAnnotations"


def proposals_topic(set_name: str) -> Topic:
    """The topic of proposal set ``set_name`` (``eb+isl+sb`` -> ``/proposals/eb_isl_sb``).

    ROS names allow only letters, digits and single underscores in a token
    that does not start with a digit: ``+`` and every other character are
    written ``_``, repeated underscores collapse.

    Raises:
        ValueError: nothing left of the name, or it starts with a digit.
    """
    token = re.sub(r"_+", "_", re.sub(r"[^A-Za-z0-9_]", "_", set_name)).strip("_")
    if not token or token[0].isdigit():
        msg = f"Expected a proposal set name starting with a letter, but got {set_name!r}"
        raise ValueError(msg)
    return Topic(PROPOSALS_PREFIX + token, BOXES_MSGTYPE, f"proposals of {set_name}, best first")


def annotations_topic(boxes: Topic) -> Topic:
    """The Foxglove display mirror of a boxes topic (``<topic>/annotations``)."""
    return Topic(
        boxes.name + ANNOTATIONS_SUFFIX, ANNOTATIONS_MSGTYPE, f"display mirror of {boxes.name}"
    )


#: Topics named by a pattern, in the order of docs/schema.md.
TOPIC_PATTERNS: tuple[Topic, ...] = (
    Topic(SALIENCY_PREFIX + "<method>", SALIENCY_MSGTYPE, "a method's saliency map, mono8 0..255"),
    Topic(
        PROPOSALS_PREFIX + "<set>",
        BOXES_MSGTYPE,
        "box proposals of a set (`rliac-eval boxes`), best first, the score in each "
        "hypothesis; `+` in the set name written `_`",
    ),
    Topic(
        PROPOSALS_PREFIX + "<set>" + ANNOTATIONS_SUFFIX,
        ANNOTATIONS_MSGTYPE,
        "display mirror of `/proposals/<set>`",
    ),
)


# Metadata record.
METADATA_NAME = "rliac"
INDEX_METADATA_NAME = "rliac.index"
REGIONS_METADATA_NAME = "rliac.regions"
#: Metadata record of a ground-truth layer: where its truth came from.
GROUND_TRUTH_METADATA_NAME = "rliac.ground_truth"
#: Metadata record of a converted recording: whether and how depth was registered to rgb.
DEPTH_METADATA_NAME = "rliac.depth"
#: ``layer_name`` of a ground-truth layer (``rliac-data annotations commit``).
GROUND_TRUTH_LAYER = "ground-truth"


@dataclass(frozen=True)
class MetadataKey:
    """A key of the ``rliac`` metadata record (values are strings)."""

    name: str
    content: str


METADATA_KEYS: tuple[MetadataKey, ...] = (
    MetadataKey("schema_version", "version of this schema"),
    MetadataKey("kind", "`dataset` (frames) or `layer` (derived topics matched by frame name)"),
    MetadataKey("dataset_name", "name of the dataset"),
    MetadataKey("source_format", "format it was converted from (ensta-rosbag, synthetic, ...)"),
    MetadataKey("converter", "program that wrote the file"),
    MetadataKey("converter_version", "its version"),
    MetadataKey("frame_count", "number of frames"),
    MetadataKey("depth_unit", "`mm`"),
    MetadataKey("depth_metric", "`true`, or `false` when depth is normalised, not metric"),
    MetadataKey("poses", "`measured`, `estimated` or `none`"),
    MetadataKey("eval_split", "JSON list of the frame names held out for evaluation"),
    MetadataKey("areas", "JSON list of the area names"),
    MetadataKey("camera", "JSON object of the intrinsics (px)"),
    MetadataKey(
        "intrinsics",
        "`calibrated` (from the source), or `assumed` (defaults: square pixels, Kinect 1 field of view)",
    ),
    MetadataKey("segmentation_profile", "segmentation profile that fits (floor, tabletop) or ``"),
    MetadataKey("source_content_hash", "layers: content hash of the dataset they derive from"),
    MetadataKey("layer_name", "layers: what they hold (`segmentation`, `ground-truth`, ...)"),
    MetadataKey("content_hash", "sha256 over every message (topic, stamp, bytes) in order"),
)


__all__ = [
    "ANNOTATIONS_MSGTYPE",
    "ANNOTATIONS_SUFFIX",
    "AREA",
    "BASE_FRAME",
    "BOXES_MSGTYPE",
    "CAMERA_FRAME",
    "CAMERA_INFO",
    "CHUNK_SIZE_BYTES",
    "COMPRESSION",
    "DEPTH",
    "DEPTH_ENCODING",
    "DEPTH_METADATA_NAME",
    "DEPTH_UNIT",
    "FRAME",
    "GROUND_TRUTH_LAYER",
    "GROUND_TRUTH_METADATA_NAME",
    "GT_BOXES",
    "GT_BOXES_ANNOTATIONS",
    "GT_IGNORE",
    "GT_NOT_SALIENT",
    "GT_SALIENCY",
    "GT_SALIENT",
    "INDEX_METADATA_NAME",
    "MAP",
    "MAP_FRAME",
    "MASK_ENCODING",
    "MESSAGE_ENCODING",
    "METADATA_KEYS",
    "METADATA_NAME",
    "NOT_SALIENT",
    "ODOM_FRAME",
    "POSE",
    "PROFILE",
    "PROPOSALS_PREFIX",
    "REGIONS_METADATA_NAME",
    "RGB",
    "RGB_ENCODING",
    "SALIENCY_MSGTYPE",
    "SALIENCY_PREFIX",
    "SALIENT",
    "SCHEMA_ENCODING",
    "SCHEMA_VERSION",
    "SEG_BOXES",
    "SEG_BOXES_ANNOTATIONS",
    "SEG_MASK",
    "TF",
    "TF_STATIC",
    "TOPICS",
    "TOPIC_PATTERNS",
    "UNAVAILABLE",
    "UNDETERMINED",
    "MetadataKey",
    "Topic",
    "annotations_topic",
    "proposals_topic",
    "saliency_topic",
]
