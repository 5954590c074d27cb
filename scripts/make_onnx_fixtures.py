#!/usr/bin/env python3
"""Builds the ONNX fixtures of test/fixtures/onnx/ (NetworkSegmenter's tests and bench_network_segmenter).

Every graph is written here, with the `onnx` package (no third-party model code or weights):

  python3 -m venv /tmp/venv-onnx && /tmp/venv-onnx/bin/pip install onnx numpy
  /tmp/venv-onnx/bin/python scripts/make_onnx_fixtures.py            # writes test/fixtures/onnx/

The script is deterministic (fixed seeds, fixed producer strings): run twice, it writes byte-identical files.

Constant-output graphs. OpenCV 4.6 folds or refuses graphs whose outputs are bare constants, and its Add/Mul do
not broadcast a small non-constant tensor onto a larger constant (the failure YOLOv8 exports hit). So each output
is built from the input and from constants of its own shape:

  images -> GlobalAveragePool -> Conv (zero weights) -> Resize (sizes) -> zeros of the constant's shape
         -> Add constant -> Pad (zeros) to the output's length -> Add of the runs -> Reshape

The output does not depend on the image, but the graph takes it and OpenCV runs every layer. Only the runs of
anchors that hold something are stored; the rest of the N anchors are zeros added by Pad (a score of 0 is below
every threshold). Prototypes are stored at 1/4 of their resolution and up-sampled by a nearest Resize, so a mask
rectangle's edges lie on multiples of 16 input pixels; the rest of the 32 channels are zeros.

The expected results are in the comments of test/unit/segment/test_network_segmenter.cpp, worked out from the
tables below: 640x480 images into a 640x640 input are letterboxed with 80 rows of padding above and below (scale
1), so an image pixel (u, v) is the input pixel (u, v + 80) (YOLOX: (u, v), padding below).
"""

import math
import os
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OPSET = 12
NM = 32  # mask coefficients / prototype channels
IN = 640  # input width and height of the constant fixtures
GRID = sum((IN // s) * (IN // s) for s in (8, 16, 32))  # 8400 cells of strides 8, 16, 32
OUT_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "test", "fixtures", "onnx")


class Graph:
    """Nodes and initializers of one graph, with unique names."""

    def __init__(self, size=IN):
        self.size = size
        self.nodes = []
        self.inits = []
        self.count = 0

    def name(self, stem):
        self.count += 1
        return "%s_%d" % (stem, self.count)

    def const(self, array, stem="c"):
        n = self.name(stem)
        self.inits.append(numpy_helper.from_array(array, n))
        return n

    def node(self, op, inputs, stem, **attrs):
        out = self.name(stem)
        self.nodes.append(helper.make_node(op, inputs, [out], name=out, **attrs))
        return out

    def zeros_like_input(self, shape):
        """A zero tensor of the 4-D shape, computed from the input (so that OpenCV keeps the layers)."""
        pooled = self.node("GlobalAveragePool", ["images"], "pool")
        conv = self.node("Conv", [pooled, self.const(np.zeros((shape[1], 3, 1, 1), np.float32), "w")], "zero",
                         kernel_shape=[1, 1])
        return self.node("Resize", [conv, self.const(np.zeros(0, np.float32), "roi"),
                                    self.const(np.zeros(0, np.float32), "scales"),
                                    self.const(np.array(shape, np.int64), "sizes")], "zeros", mode="nearest")

    def constant(self, array):
        """The 4-D constant as a tensor computed from the input."""
        return self.node("Add", [self.zeros_like_input(array.shape), self.const(array.astype(np.float32))], "value")

    def sparse(self, full, axis):
        """The 4-D array `full` (mostly zeros): its non-zero runs along `axis` padded back to full length, summed."""
        other = tuple(a for a in range(4) if a != axis)
        used = np.flatnonzero(np.any(full != 0, axis=other))
        runs = []
        for i in used:
            if runs and i - runs[-1][1] <= 16:
                runs[-1][1] = i + 1
            else:
                runs.append([i, i + 1])
        parts = []
        for begin, end in runs:
            index = [slice(None)] * 4
            index[axis] = slice(begin, end)
            pads = [0] * 8
            pads[axis] = begin
            pads[4 + axis] = full.shape[axis] - end
            parts.append(self.node("Pad", [self.constant(full[tuple(index)]), self.const(np.array(pads, np.int64))],
                                   "pad", mode="constant"))
        # Pairwise Adds, not one Sum: OpenCV 4.5 (Debian 11) imports Sum of two inputs only.
        total = parts[0]
        for part in parts[1:]:
            total = self.node("Add", [total, part], "sum")
        return total

    def reshape(self, tensor, shape, out):
        self.nodes.append(helper.make_node("Reshape", [tensor, self.const(np.array(shape, np.int64), "shape")], [out],
                                           name=out))

    def save(self, file_name, outputs):
        graph = helper.make_graph(
            self.nodes, os.path.splitext(file_name)[0],
            [helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, self.size, self.size])],
            [helper.make_tensor_value_info(n, TensorProto.FLOAT, list(s)) for n, s in outputs], initializer=self.inits)
        model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                                  producer_name="substation_perception/scripts/make_onnx_fixtures.py",
                                  producer_version="1")
        model.ir_version = 7
        onnx.checker.check_model(model)
        with open(os.path.join(OUT_DIR, file_name), "wb") as f:
            f.write(model.SerializeToString())


def add_channels_first(g, table, out="output0"):
    """[1, C, N] (YOLOv8): table is an N x C array."""
    full = np.ascontiguousarray(table.T)[None, :, None, :]  # [1, C, 1, N]
    g.reshape(g.sparse(full, 3), [1, table.shape[1], table.shape[0]], out)
    return out, (1, table.shape[1], table.shape[0])


def add_anchors_first(g, table, out="output0"):
    """[1, N, C] (YOLOv5, YOLOX): table is an N x C array."""
    full = table[None, :, :, None]  # [1, N, C, 1]
    g.reshape(g.sparse(full, 1), [1, table.shape[0], table.shape[1]], out)
    return out, (1, table.shape[0], table.shape[1])


def add_prototypes(g, rects, factor=4, out="output1"):
    """[1, 32, IN/4, IN/4]: channel k = +10 inside rects[k] (input pixels, multiples of 4*factor), -10 outside;
    channels without a rectangle are zeros."""
    side = IN // 4
    low = np.full((1, len(rects), side // factor, side // factor), -10.0, np.float32)
    for k, (x0, y0, x1, y1) in enumerate(rects):
        q = 4 * factor
        assert all(v % q == 0 for v in (x0, y0, x1, y1)), "rectangle edges must be multiples of %d" % q
        low[0, k, y0 // q:y1 // q, x0 // q:x1 // q] = 10.0
    used = g.node("Resize", [g.constant(low), g.const(np.zeros(0, np.float32), "roi"),
                             g.const(np.array([1, 1, factor, factor], np.float32), "scales")], "protos",
                  mode="nearest", coordinate_transformation_mode="asymmetric", nearest_mode="floor")
    rest = g.zeros_like_input((1, NM - len(rects), side, side))
    g.nodes.append(helper.make_node("Concat", [used, rest], [out], name=out, axis=1))
    return out, (1, NM, side, side)


def box(x0, y0, x1, y1):
    return [(x0 + x1) / 2.0, (y0 + y1) / 2.0, float(x1 - x0), float(y1 - y0)]


# The shared scene, input pixels of a 640x480 image letterboxed into 640x640 (80 rows of padding above).
# box, class scores (breaker, transformer), prototype channel
SCENE = [
    ((100, 180, 300, 380), (0.9, 0.05), 0),   # kept: id 1
    ((112, 192, 312, 392), (0.8, 0.0), 0),    # same class, IoU 0.79 with the first: suppressed
    ((120, 200, 320, 400), (0.1, 0.7), 1),    # other class, IoU 0.68 with the first: kept per class, not agnostic
    ((400, 120, 560, 280), (0.0, 0.6), 2),    # kept
    ((500, 40, 700, 200), (0.5, 0.0), 3),     # kept, clipped to the image (x < 640, image y >= 0)
    ((20, 500, 60, 540), (0.2, 0.0), 0),      # below the score threshold 0.25
]
MASK_RECTS = [(64, 160, 256, 352), (128, 240, 336, 416), (432, 96, 576, 256), (480, 0, 640, 160)]
# anchor index of each scene row in the N anchors (spread, so that several runs are stored)
V8_INDEX = [3, 4, 900, 901, 5000, 8399]
V5_INDEX = [0, 7, 1200, 12000, 25199, 20000]
# YOLOv5: objectness, class scores (score = objectness x class score: the same scores as SCENE), plus one row
# whose class score passes the threshold but whose product does not
V5_SCORES = [(1.0, (0.9, 0.05)), (0.8, (1.0, 0.0)), (0.875, (0.1, 0.8)), (0.75, (0.0, 0.8)), (0.5, (1.0, 0.0)),
             (0.9, (0.2, 0.0))]
V5_LOW_PRODUCT = ((200, 400, 260, 460), 0.2, (0.0, 1.0), 15000)


def yolov8(seg):
    nc = 2
    table = np.zeros((GRID, 4 + nc + (NM if seg else 0)), np.float32)
    for (b, scores, ch), i in zip(SCENE, V8_INDEX):
        table[i, 0:4] = box(*b)
        table[i, 4:6] = scores
        if seg:
            table[i, 6 + ch] = 1.0
    g = Graph()
    outputs = [add_channels_first(g, table)]
    if seg:
        outputs.append(add_prototypes(g, MASK_RECTS))
    g.save("yolov8_seg.onnx" if seg else "yolov8_det.onnx", outputs)


def yolov5(seg):
    nc = 2
    table = np.zeros((3 * GRID, 5 + nc + (NM if seg else 0)), np.float32)
    for (b, _, ch), (obj, cls), i in zip(SCENE, V5_SCORES, V5_INDEX):
        table[i, 0:4] = box(*b)
        table[i, 4] = obj
        table[i, 5:7] = cls
        if seg:
            table[i, 7 + ch] = 1.0
    b, obj, cls, i = V5_LOW_PRODUCT
    table[i, 0:4] = box(*b)
    table[i, 4] = obj
    table[i, 5:7] = cls
    g = Graph()
    outputs = [add_anchors_first(g, table)]
    if seg:
        outputs.append(add_prototypes(g, MASK_RECTS))
    g.save("yolov5_seg.onnx" if seg else "yolov5_det.onnx", outputs)


def yolox():
    """Raw YOLOX head: the same boxes in image pixels (YOLOX pads below: input = image pixels), each put in a cell
    of one stride, with the offsets and log sizes that decode to it."""
    table = np.zeros((GRID, 7), np.float32)
    # scene row -> (stride, gx, gy)
    cells = [(8, 25, 25), (16, 13, 13), (32, 6, 6), (8, 60, 15), (16, 37, 2), (8, 5, 55)]
    base = {8: 0, 16: (IN // 8) ** 2, 32: (IN // 8) ** 2 + (IN // 16) ** 2}
    for (b, scores, _), (s, gx, gy) in zip(SCENE, cells):
        x0, y0, x1, y1 = b[0], b[1] - 80, b[2], b[3] - 80  # image pixels
        cx, cy, w, h = box(x0, y0, x1, y1)
        i = base[s] + gy * (IN // s) + gx
        table[i] = [cx / s - gx, cy / s - gy, math.log(w / s), math.log(h / s), 1.0, scores[0], scores[1]]
    g = Graph()
    g.save("yolox.onnx", [add_anchors_first(g, table)])


def unknown_layout():
    """[1, 100, 7]: anchors first, but 100 is neither the YOLOX grid (8400) nor 3x it (YOLOv5)."""
    table = np.zeros((100, 7), np.float32)
    table[0] = box(0, 0, 10, 10) + [1.0, 1.0, 0.0]
    g = Graph()
    g.save("unknown_layout.onnx", [add_anchors_first(g, table)])


def bench_yolov8_seg_20():
    """20 detections with masks in a 640x480 frame (a 5 x 4 grid of boxes), for bench_network_segmenter."""
    table = np.zeros((GRID, 4 + 20 + NM), np.float32)  # 20 classes, one per box
    rects = []
    for k in range(20):
        i, j = k % 5, k // 5
        x0, y0 = 128 * i + 16, 80 + 120 * j + 16
        table[4000 + k, 0:4] = box(x0, y0, x0 + 96, y0 + 88)
        table[4000 + k, 4 + k] = 0.9 - 0.01 * k
        table[4000 + k, 24 + k] = 1.0
        rx, ry = (x0 // 32) * 32, (y0 // 32) * 32
        rects.append((rx, ry, rx + 96, ry + 96))
    g = Graph()
    g.save("bench_yolov8_seg_20.onnx", [add_channels_first(g, table), add_prototypes(g, rects, factor=8)])


def conv2d(x, w, b, stride, pad):
    """NCHW convolution (batch 1), float64."""
    x = np.pad(x, ((0, 0), (0, 0), (pad, pad), (pad, pad)))
    co, ci, kh, kw = w.shape
    oh = (x.shape[2] - kh) // stride + 1
    ow = (x.shape[3] - kw) // stride + 1
    out = np.zeros((1, co, oh, ow))
    for dy in range(kh):
        for dx in range(kw):
            patch = x[0, :, dy:dy + stride * oh:stride, dx:dx + stride * ow:stride]  # ci, oh, ow
            out[0] += np.einsum("oc,chw->ohw", w[:, :, dy, dx], patch)
    return out + b[None, :, None, None]


def tiny_conv_image(size=64):
    """The test image (bgr8): pixel (x, y) channel c (B, G, R) = (5x + 3y + 40c) mod 256; the C++ test builds it
    the same way."""
    y, x, c = np.meshgrid(np.arange(size), np.arange(size), np.arange(3), indexing="ij")
    return ((5 * x + 3 * y + 40 * c) % 256).astype(np.uint8)


def tiny_conv():
    """A real network: three Conv (+Relu) layers with fixed weights, then Sigmoid and a per-channel scale and
    offset (boxes of 8 to 32 pixels), its output in the yolov8_det layout
    [1, 4+2, 64] for a 64x64 input; the expected output for tiny_conv_image() goes next to it."""
    rng = np.random.default_rng(20261218)
    w1 = rng.normal(0, 0.5, (8, 3, 3, 3)).astype(np.float32)
    b1 = rng.normal(0, 0.1, 8).astype(np.float32)
    w2 = rng.normal(0, 0.3, (8, 8, 3, 3)).astype(np.float32)
    b2 = rng.normal(0, 0.1, 8).astype(np.float32)
    w3 = rng.normal(0, 0.3, (6, 8, 1, 1)).astype(np.float32)
    b3 = rng.normal(0, 0.1, 6).astype(np.float32)
    scale = np.array([64, 64, 24, 24, 1, 1], np.float32).reshape(1, 6, 1, 1)  # cx, cy in 0..64; w, h in 8..32
    offset = np.array([0, 0, 8, 8, 0, 0], np.float32).reshape(1, 6, 1, 1)
    g = Graph(size=64)
    c1 = g.node("Conv", ["images", g.const(w1), g.const(b1)], "conv", kernel_shape=[3, 3], strides=[2, 2],
                pads=[1, 1, 1, 1])
    r1 = g.node("Relu", [c1], "relu")
    c2 = g.node("Conv", [r1, g.const(w2), g.const(b2)], "conv", kernel_shape=[3, 3], strides=[2, 2], pads=[1, 1, 1, 1])
    r2 = g.node("Relu", [c2], "relu")
    c3 = g.node("Conv", [r2, g.const(w3), g.const(b3)], "conv", kernel_shape=[1, 1], strides=[2, 2])
    s3 = g.node("Sigmoid", [c3], "sigmoid")
    m3 = g.node("Mul", [s3, g.const(scale)], "scale")
    a3 = g.node("Add", [m3, g.const(offset)], "offset")
    g.reshape(a3, [1, 6, 64], "output0")
    g.save("tiny_conv_yolov8_det.onnx", [("output0", (1, 6, 64))])

    image = tiny_conv_image()
    blob = (image[:, :, ::-1].astype(np.float64) / 255.0).transpose(2, 0, 1)[None]  # RGB, NCHW
    x = np.maximum(conv2d(blob, w1.astype(np.float64), b1.astype(np.float64), 2, 1), 0)
    x = np.maximum(conv2d(x, w2.astype(np.float64), b2.astype(np.float64), 2, 1), 0)
    x = conv2d(x, w3.astype(np.float64), b3.astype(np.float64), 2, 0)
    out = (1 / (1 + np.exp(-x)) * scale.astype(np.float64) + offset.astype(np.float64)).reshape(6, 64)
    best = int(np.argmax(out[4:6].max(axis=0)))
    cls = int(np.argmax(out[4:6, best]))
    with open(os.path.join(OUT_DIR, "tiny_conv_yolov8_det_expected.txt"), "w") as f:
        f.write("# tiny_conv_yolov8_det.onnx on tiny_conv_image() (bgr8 64x64, blob = RGB / 255), computed in numpy\n")
        f.write("# line 1: best anchor, its class, score, cx, cy, w, h; then output0 [1, 6, 64], one row per line\n")
        f.write("%d %d %.9g %.9g %.9g %.9g %.9g\n" % ((best, cls, out[4 + cls, best]) + tuple(out[0:4, best])))
        for row in out:
            f.write(" ".join("%.9g" % v for v in row) + "\n")


def broadcast_add():
    """What OpenCV 4.6 cannot run in a YOLOv8 head: an Add of two computed tensors of shapes [1, 2, N] and
    [1, 1, N] (the anchor decode broadcasts). OpenCV 4.6 imports the graph, then fails in the first forward pass."""
    g = Graph(size=64)
    conv = g.node("Conv", ["images", g.const(np.full((3, 3, 1, 1), 0.1, np.float32))], "conv", kernel_shape=[1, 1],
                  strides=[8, 8])
    flat = g.node("Reshape", [conv, g.const(np.array([1, 3, 64], np.int64), "shape")], "flat")
    two = g.node("Slice", [flat, g.const(np.array([0], np.int64)), g.const(np.array([2], np.int64)),
                           g.const(np.array([1], np.int64))], "slice")
    one = g.node("Slice", [flat, g.const(np.array([2], np.int64)), g.const(np.array([3], np.int64)),
                           g.const(np.array([1], np.int64))], "slice")
    g.nodes.append(helper.make_node("Add", [two, one], ["output0"], name="output0"))
    g.save("broadcast_add.onnx", [("output0", (1, 2, 64))])


def chunk_shape_add():
    """What OpenCV 4.6 cannot import in an un-simplified YOLOv8/YOLO11 export (measured on real exports: the first
    failing node of their Detect head): torch's shape arithmetic for `distance.chunk(2, 1)`, an Add on a tensor's
    computed Shape. 4.6 fails at import ("blob_0.size == blob_1.size in function 'parseBias'"); 4.7+ import it."""
    g = Graph(size=64)
    conv = g.node("Conv", ["images", g.const(np.full((4, 3, 1, 1), 0.1, np.float32))], "conv", kernel_shape=[1, 1],
                  strides=[8, 8])
    flat = g.node("Reshape", [conv, g.const(np.array([1, 4, 64], np.int64), "shape")], "flat")
    shape = g.node("Shape", [flat], "shape_of")
    dim1 = g.node("Gather", [shape, g.const(np.array([1], np.int64), "index")], "gather", axis=0)
    end = g.node("Add", [dim1, g.const(np.array([1], np.int64), "one")], "add")
    g.nodes.append(helper.make_node("Slice", [flat, g.const(np.array([0], np.int64), "start"), end,
                                              g.const(np.array([1], np.int64), "axis")], ["output0"], name="output0"))
    g.save("chunk_shape_add.onnx", [("output0", (1, 4, 64))])


def main():
    os.makedirs(OUT_DIR, exist_ok=True)
    yolov8(seg=True)
    yolov8(seg=False)
    yolov5(seg=True)
    yolov5(seg=False)
    yolox()
    unknown_layout()
    bench_yolov8_seg_20()
    tiny_conv()
    broadcast_add()
    chunk_shape_add()
    with open(os.path.join(OUT_DIR, "classes.txt"), "w") as f:
        f.write("# class names of the fixtures, one a line\nbreaker\n\ntransformer\n")
    with open(os.path.join(OUT_DIR, "classes.yaml"), "w") as f:
        f.write("path: ../datasets/substation\nnames:\n  0: breaker\n  1: transformer\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
