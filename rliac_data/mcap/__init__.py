"""The unified MCAP file: reader, atomic writer, ROS 2 messages, typestore, image codecs.

Modules: :mod:`.reader` (``open_dataset``, indexed random access),
:mod:`.writer` (``DatasetWriter``), :mod:`.messages` (records <-> ROS 2
messages), :mod:`.typestore` (rosbags typestore with vision_msgs and
foxglove_msgs), :mod:`.images` (image and depth codecs).
"""
