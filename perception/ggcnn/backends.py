"""Inference backends for GG-CNN: torch, ONNX Runtime and OpenCV DNN.

Each backend is a callable ``run(x: float32 [1,1,H,W]) -> 4 arrays [H,W]`` (quality, cos, sin,
width/150, raw). Exported backends are built from the same torch network (ONNX export in memory)
and are only used when they match torch within the configured tolerance.
"""

from __future__ import annotations

import io
import warnings

import numpy as np
import torch

BACKENDS = ("torch", "torch_cl", "onnxruntime", "opencv")


class FusedHeads(torch.nn.Module):
    """The same network with its four 2x2 heads concatenated into one 4-channel convolution.

    Mathematically identical to the original (the heads read the same features); one
    convolution instead of four is faster on CPU and gives exporters a smaller graph.
    """

    def __init__(self, net: torch.nn.Module):
        super().__init__()
        heads = [net.pos_output, net.cos_output, net.sin_output, net.width_output]
        self.body = torch.nn.ModuleList([m for n, m in net.named_children() if not n.endswith("_output")])
        self.act_last = not hasattr(net, "features")
        h0 = heads[0]
        self.head = torch.nn.Conv2d(h0.in_channels, 4, h0.kernel_size, stride=h0.stride, padding=h0.padding)
        with torch.no_grad():
            self.head.weight.copy_(torch.cat([h.weight for h in heads], 0))
            self.head.bias.copy_(torch.cat([h.bias for h in heads], 0))

    def forward(self, x):
        for m in self.body:
            x = torch.relu(m(x)) if self.act_last else m(x)
        return self.head(x)


class TorchBackend:
    """Plain torch forward pass under ``inference_mode``."""

    name = "torch"

    def __init__(self, net: torch.nn.Module, threads: int, size: int):
        torch.set_num_threads(threads)
        self.net = net.eval()

    def __call__(self, x: np.ndarray):
        with torch.inference_mode():
            out = self.net(torch.from_numpy(x))
        return [o[0, 0].numpy() for o in out]


class TorchChannelsLastBackend:
    """torch with fused heads and channels-last (NHWC) tensors: oneDNN's fast layout on CPU."""

    name = "torch_cl"

    def __init__(self, net: torch.nn.Module, threads: int, size: int):
        torch.set_num_threads(threads)
        self.net = FusedHeads(net).eval().to(memory_format=torch.channels_last)

    def __call__(self, x: np.ndarray):
        with torch.inference_mode():
            out = self.net(torch.from_numpy(x).contiguous(memory_format=torch.channels_last))
        out = out[0].contiguous().numpy()
        return [out[i] for i in range(4)]


def export_onnx(net: torch.nn.Module, size: int, opset: int) -> bytes:
    """The network (heads fused) as ONNX bytes: input ``depth`` [1,1,S,S], output ``maps`` [1,4,S,S]."""
    buf = io.BytesIO()
    dummy = torch.zeros(1, 1, size, size)
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(FusedHeads(net).eval(), (dummy,), buf, input_names=["depth"],
                          output_names=["maps"], opset_version=opset, dynamo=False)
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
        out = self.sess.run(None, {"depth": x})[0][0]
        return [out[i] for i in range(4)]


class OpenCVBackend:
    name = "opencv"

    def __init__(self, net: torch.nn.Module, threads: int, size: int, opset: int = 17):
        import cv2

        cv2.setNumThreads(threads)
        data = np.frombuffer(export_onnx(net, size, opset), np.uint8)
        self.net = cv2.dnn.readNetFromONNX(data)

    def __call__(self, x: np.ndarray):
        self.net.setInput(x)
        out = self.net.forward()[0]
        return [out[i] for i in range(4)]


def make_backend(name: str, net: torch.nn.Module, threads: int, size: int, opset: int = 17):
    if name == "torch":
        return TorchBackend(net, threads, size)
    if name == "torch_cl":
        return TorchChannelsLastBackend(net, threads, size)
    if name == "onnxruntime":
        return OnnxRuntimeBackend(net, threads, size, opset)
    if name == "opencv":
        return OpenCVBackend(net, threads, size, opset)
    raise ValueError(f"unknown backend '{name}' (known: auto, {', '.join(BACKENDS)})")


def max_difference(a, b) -> float:
    return float(max(np.max(np.abs(np.asarray(x) - np.asarray(y))) for x, y in zip(a, b)))
