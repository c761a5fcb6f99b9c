"""Inference backends for GG-CNN: torch, ONNX Runtime and OpenCV DNN.

Each backend is a callable ``run(x: float32 [1,1,H,W]) -> 4 arrays [H,W]`` (quality, cos, sin,
width/150, raw). Exported backends are built from the same torch network (ONNX export in memory)
and are only used when they match torch within the configured tolerance.
"""

from __future__ import annotations

import io

import numpy as np
import torch

BACKENDS = ("torch", "onnxruntime", "opencv")


class TorchBackend:
    name = "torch"

    def __init__(self, net: torch.nn.Module, threads: int, size: int):
        torch.set_num_threads(threads)
        self.net = net.eval()

    def __call__(self, x: np.ndarray):
        with torch.inference_mode():
            out = self.net(torch.from_numpy(x))
        return [o[0, 0].numpy() for o in out]


def export_onnx(net: torch.nn.Module, size: int, opset: int) -> bytes:
    """The network as ONNX bytes, input ``depth`` [1,1,size,size], outputs pos/cos/sin/width."""
    buf = io.BytesIO()
    dummy = torch.zeros(1, 1, size, size)
    with torch.no_grad():
        torch.onnx.export(net.eval(), (dummy,), buf, input_names=["depth"],
                          output_names=["pos", "cos", "sin", "width"], opset_version=opset,
                          dynamo=False)
    return buf.getvalue()


class OnnxRuntimeBackend:
    name = "onnxruntime"

    def __init__(self, net: torch.nn.Module, threads: int, size: int, opset: int = 17):
        import onnxruntime as ort

        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
        opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        self.sess = ort.InferenceSession(export_onnx(net, size, opset), opts, providers=["CPUExecutionProvider"])

    def __call__(self, x: np.ndarray):
        return [o[0, 0] for o in self.sess.run(None, {"depth": x})]


class OpenCVBackend:
    name = "opencv"

    def __init__(self, net: torch.nn.Module, threads: int, size: int, opset: int = 17):
        import cv2

        cv2.setNumThreads(threads)
        data = np.frombuffer(export_onnx(net, size, opset), np.uint8)
        self.net = cv2.dnn.readNetFromONNX(data)
        self.outs = ["pos", "cos", "sin", "width"]

    def __call__(self, x: np.ndarray):
        self.net.setInput(x)
        return [o[0, 0] for o in self.net.forward(self.outs)]


def make_backend(name: str, net: torch.nn.Module, threads: int, size: int, opset: int = 17):
    if name == "torch":
        return TorchBackend(net, threads, size)
    if name == "onnxruntime":
        return OnnxRuntimeBackend(net, threads, size, opset)
    if name == "opencv":
        return OpenCVBackend(net, threads, size, opset)
    raise ValueError(f"unknown backend '{name}' (known: auto, {', '.join(BACKENDS)})")


def max_difference(a, b) -> float:
    return float(max(np.max(np.abs(np.asarray(x) - np.asarray(y))) for x, y in zip(a, b)))
