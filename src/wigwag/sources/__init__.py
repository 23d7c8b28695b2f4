"""Input sources: cameras, video files, GIFs, image folders and OpenPose JSON folders."""

from __future__ import annotations

from wigwag.sources.base import IMAGE_SUFFIXES, VIDEO_SUFFIXES, PacedSource, Source, SourceBase, open_source
from wigwag.sources.images import GifSource, ImageFolderSource
from wigwag.sources.openpose import OpenPoseSource
from wigwag.sources.video import CameraSource, VideoFileSource

__all__ = [
    "IMAGE_SUFFIXES",
    "VIDEO_SUFFIXES",
    "CameraSource",
    "GifSource",
    "ImageFolderSource",
    "OpenPoseSource",
    "PacedSource",
    "Source",
    "SourceBase",
    "VideoFileSource",
    "open_source",
]
