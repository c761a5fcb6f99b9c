"""Perception: concurrent workers for detection, body/hand segmentation and GG-CNN grasps.

Modules (one job each): :mod:`.workers` (threads, layers, store, snapshot), :mod:`.types`
(immutable results and the snapshot), :mod:`.detection` (depth regions / ONNX YOLO),
:mod:`.segmentation` (skin hand model, person-layer body model, ONNX), :mod:`.target` (the
handover object from candidates and masks), :mod:`.grasp` (imaginary plane, GG-CNN, human filter,
pose), :mod:`.build` (wiring from ``perception.yaml``), :mod:`.evaluate` (truth metrics),
:mod:`.overlay` (PNG overlays), :mod:`.imaging` (array helpers), :mod:`.onnx_backend`.
GG-CNN itself: :mod:`perception.ggcnn`. Start with ``perception/README.md``.
"""
