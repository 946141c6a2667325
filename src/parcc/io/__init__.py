"""Interop: pictures of scenes, and scenes from (and to) detection annotations.

* :mod:`parcc.io.render`: SVG and PNG pictures (:func:`scene_svg`,
  :func:`scenes_svg`, :func:`scenes_png`, :func:`render`);
* :mod:`parcc.io.notebook`: notebook pictures of scenes and specifications,
  and :class:`SceneList`;
* :mod:`parcc.io.palette`: class colours and hatches;
* importers :func:`load_coco`, :func:`load_yolo`, :func:`load_voc`,
  :func:`load_csv` and exporters :func:`scenes_to_coco`, :func:`export_yolo`,
  :func:`scenes_to_csv`, all sharing :class:`ImportOptions`.

Image formats use y down and top-left corners; scenes use y up and centres.
Every conversion happens here, at the border, and nowhere else.
"""

from .coco import coco_to_scenes, load_coco, scenes_to_coco
from .common import AnnotationError, ImportOptions, clean_class, image_size
from .csvio import csv_text_to_scenes, load_csv, scenes_to_csv
from .notebook import SceneList
from .palette import Palette, Style
from .render import picture_size, render, scene_svg, scenes_png, scenes_svg
from .voc import load_voc, voc_text_to_scene
from .yolo import export_yolo, load_yolo, yolo_text_to_scene

__all__ = [
    "scene_svg", "scenes_svg", "scenes_png", "render", "picture_size", "SceneList", "Palette", "Style",
    "ImportOptions", "AnnotationError", "clean_class", "image_size",
    "load_coco", "coco_to_scenes", "scenes_to_coco",
    "load_yolo", "yolo_text_to_scene", "export_yolo",
    "load_voc", "voc_text_to_scene",
    "load_csv", "csv_text_to_scenes", "scenes_to_csv",
]
