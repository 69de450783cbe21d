"""Builds the tiny ONNX models the tests use to check signnav's ONNX adapters (detector and
monocular depth). They compute simple known functions of their inputs, so a test can
tell whether the adapter fed the right tensors and decoded the outputs correctly.

    python3 scripts/make_test_models.py OUT_DIR      (needs the `onnx` package)
"""
import os
import sys

import onnx
from onnx import TensorProto, helper


def detector(path):
    # boxes [1, 2, 4]: constant cxcywh-normalised boxes.
    # logits [1, 2, T]: box 0 = 4 * mean(pixels), box 1 = -4 * mean(pixels) - 2, the same
    # for every prompt token (input_ids enter with weight 0, so they must be fed).
    nodes = [
        helper.make_node("ReduceMean", ["pixel_values"], ["mean4"], keepdims=1),
        helper.make_node("Reshape", ["mean4", "shape111"], ["mean"]),
        helper.make_node("Mul", ["mean", "gain"], ["scaled"]),
        helper.make_node("Add", ["scaled", "bias"], ["per_box"]),
        helper.make_node("Cast", ["input_ids"], ["ids_f"], to=TensorProto.FLOAT),
        helper.make_node("Cast", ["attention_mask"], ["mask_f"], to=TensorProto.FLOAT),
        helper.make_node("Mul", ["ids_f", "mask_f"], ["tok"]),
        helper.make_node("Mul", ["tok", "zero"], ["tok0"]),
        helper.make_node("Unsqueeze", ["tok0", "axis1"], ["tok1"]),
        helper.make_node("Add", ["per_box", "tok1"], ["logits"]),
        helper.make_node("Identity", ["box_values"], ["boxes"]),
    ]
    inits = [
        helper.make_tensor("shape111", TensorProto.INT64, [3], [1, 1, 1]),
        helper.make_tensor("gain", TensorProto.FLOAT, [1, 2, 1], [4.0, -4.0]),
        helper.make_tensor("bias", TensorProto.FLOAT, [1, 2, 1], [0.0, -2.0]),
        helper.make_tensor("zero", TensorProto.FLOAT, [], [0.0]),
        helper.make_tensor("axis1", TensorProto.INT64, [1], [1]),
        helper.make_tensor(
            "box_values", TensorProto.FLOAT, [1, 2, 4],
            [0.5, 0.5, 0.4, 0.3, 0.2, 0.2, 0.1, 0.1],
        ),
    ]
    graph = helper.make_graph(
        nodes, "tiny_detector",
        [
            helper.make_tensor_value_info("pixel_values", TensorProto.FLOAT, [1, 3, "h", "w"]),
            helper.make_tensor_value_info("input_ids", TensorProto.INT64, [1, "t"]),
            helper.make_tensor_value_info("attention_mask", TensorProto.INT64, [1, "t"]),
        ],
        [
            helper.make_tensor_value_info("boxes", TensorProto.FLOAT, [1, 2, 4]),
            helper.make_tensor_value_info("logits", TensorProto.FLOAT, [1, 2, "t"]),
        ],
        inits,
    )
    save(graph, path)


def depth(path):
    # depth [1, 1, h, w] = 2 + 3 * (mean over channels of the input).
    nodes = [
        helper.make_node("ReduceMean", ["image", "axes1"], ["grey"], keepdims=1),
        helper.make_node("Mul", ["grey", "three"], ["scaled"]),
        helper.make_node("Add", ["scaled", "two"], ["depth"]),
    ]
    inits = [
        helper.make_tensor("axes1", TensorProto.INT64, [1], [1]),
        helper.make_tensor("three", TensorProto.FLOAT, [], [3.0]),
        helper.make_tensor("two", TensorProto.FLOAT, [], [2.0]),
    ]
    graph = helper.make_graph(
        nodes, "tiny_depth",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, "h", "w"])],
        [helper.make_tensor_value_info("depth", TensorProto.FLOAT, [1, 1, "h", "w"])],
        inits,
    )
    save(graph, path)


def save(graph, path):
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 18)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, path)


if __name__ == "__main__":
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    detector(os.path.join(out, "tiny_detector.onnx"))
    depth(os.path.join(out, "tiny_depth.onnx"))
