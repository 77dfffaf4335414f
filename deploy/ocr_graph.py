"""Builds the OCR feature and gradient graphs for the local level's OCR loss.

Input: PP-OCRv6 small recognizer (rapidocr wheel). Outputs, for crops of
[B, 3, 48, W] (BGR, (x/255 - 0.5)/0.5), B and W fixed:
  ocr_features_bB.onnx  x -> feat, probs                   (the features; the CTC head's softmax)
  ocr_grad_bB.onnx      x, f_ref, adj_loss -> loss, adj_x  (loss = mean (feat - f_ref)^2)
and, with `line W` for the batch size, the same pair for one text line [1, 3, 48, W]:
  ocr_line_features.onnx, ocr_line_grad.onnx
and, with `head`:
  ocr_head_adj.onnx     adj_logits [N, C] -> adj_feat [N, 120]  (through the head's linear map)

onnx-ad gives silently wrong gradients unless the model is prepared first, in
this order (ASSETS.md): 1. cut at the feature tensor and append the MSE loss;
2. opset 11 -> 17; 3. auto_pad=SAME_UPPER -> explicit pads; 4. asymmetric-pad
Convs -> Pad + Conv; 5. fixed input shape, shape inference, constant folding.
"""
import sys

import numpy as np
import onnx
from onnx import helper, numpy_helper, shape_inference, version_converter, TensorProto

FEATURE = "p2o.pd_op.transpose.8.0"
PROBS = "fetch_name_0"
HEAD_WEIGHT = "linear_8.w_0"


def fixed_input(model, b, w):
    x = model.graph.input[0]
    dims = x.type.tensor_type.shape.dim
    for d, v in zip(dims, [b, 3, 48, w]):
        d.ClearField("dim_param")
        d.dim_value = v
    return model


def cut(model, outputs=(FEATURE,)):
    """Keeps only what the outputs need."""
    inferred = shape_inference.infer_shapes(model)
    e = onnx.utils.Extractor(inferred)
    return e.extract_model([model.graph.input[0].name], list(outputs))


def head_adjoint(src, out_dir):
    """adj_feat = adj_logits . W^T: a gradient on the CTC head's logits
    carried back to the features (the head is one linear map)."""
    w = next(t for t in onnx.load(src).graph.initializer if t.name == HEAD_WEIGHT)
    feat, classes = w.dims
    g = helper.make_graph(
        [helper.make_node("MatMul", ["adj_logits", "w_t"], ["adj_feat"])],
        "ocr_head_adj",
        [helper.make_tensor_value_info("adj_logits", TensorProto.FLOAT, ["n", classes])],
        [helper.make_tensor_value_info("adj_feat", TensorProto.FLOAT, ["n", feat])],
        [numpy_helper.from_array(numpy_helper.to_array(w).T.copy(), "w_t")],
    )
    m = helper.make_model(g, opset_imports=[helper.make_opsetid("", 17)])
    m.ir_version = 8
    onnx.checker.check_model(m)
    onnx.save(m, f"{out_dir}/ocr_head_adj.onnx")


def append_mse(model, batch, width):
    g = model.graph
    feat = g.output[0]
    # Declared, not inferred: at batch 1 inference loses the batch dimension.
    f_ref = helper.make_tensor_value_info("f_ref", TensorProto.FLOAT, [batch, width // 8, 120])
    g.input.append(f_ref)
    g.node.extend([
        helper.make_node("Sub", [feat.name, "f_ref"], ["mse_diff"]),
        helper.make_node("Mul", ["mse_diff", "mse_diff"], ["mse_sq"]),
        helper.make_node("ReduceMean", ["mse_sq"], ["loss"], keepdims=0),
    ])
    del g.output[:]
    g.output.append(helper.make_tensor_value_info("loss", TensorProto.FLOAT, []))
    return model


def shapes(model):
    inferred = shape_inference.infer_shapes(model)
    out = {}
    for vi in list(inferred.graph.value_info) + list(inferred.graph.input) + list(inferred.graph.output):
        out[vi.name] = [d.dim_value for d in vi.type.tensor_type.shape.dim]
    return out


def explicit_pads(model):
    sh = shapes(model)
    for n in model.graph.node:
        if n.op_type not in ("Conv", "MaxPool", "AveragePool"):
            continue
        attrs = {a.name: a for a in n.attribute}
        if "auto_pad" not in attrs or attrs["auto_pad"].s not in (b"SAME_UPPER", b"SAME_LOWER"):
            continue
        lower = attrs["auto_pad"].s == b"SAME_LOWER"
        inp = sh[n.input[0]][2:]
        if n.op_type == "Conv":
            w = [d for d in sh.get(n.input[1], [])][2:] or list(attrs["kernel_shape"].ints)
            k = list(attrs["kernel_shape"].ints) if "kernel_shape" in attrs else w
        else:
            k = list(attrs["kernel_shape"].ints)
        s = list(attrs["strides"].ints) if "strides" in attrs else [1] * len(k)
        d = list(attrs["dilations"].ints) if "dilations" in attrs else [1] * len(k)
        begin, end = [], []
        for i in range(len(k)):
            out = -(-inp[i] // s[i])
            total = max((out - 1) * s[i] + (k[i] - 1) * d[i] + 1 - inp[i], 0)
            small = total // 2
            begin.append(total - small if lower else small)
            end.append(small if lower else total - small)
        keep = [a for a in n.attribute if a.name not in ("auto_pad", "pads")]
        del n.attribute[:]
        n.attribute.extend(keep + [helper.make_attribute("pads", begin + end)])
    return model


def split_asymmetric(model):
    g = model.graph
    nodes = []
    for n in g.node:
        attrs = {a.name: a for a in n.attribute}
        if n.op_type == "Conv" and "pads" in attrs:
            p = list(attrs["pads"].ints)
            r = len(p) // 2
            if p[:r] != p[r:]:
                name = n.output[0] + "_padded"
                widths = numpy_helper.from_array(np.array([0, 0] + p[:r] + [0, 0] + p[r:], dtype=np.int64), name + "_w")
                g.initializer.append(widths)
                nodes.append(helper.make_node("Pad", [n.input[0], widths.name], [name], mode="constant"))
                n.input[0] = name
                keep = [a for a in n.attribute if a.name != "pads"]
                del n.attribute[:]
                n.attribute.extend(keep + [helper.make_attribute("pads", [0] * len(p))])
        nodes.append(n)
    del g.node[:]
    g.node.extend(nodes)
    return model


def main(src, out_dir, batch, width, names):
    from onnx_ad import reverse
    from onnx_ad.fold import fold_constants

    base = fixed_input(onnx.load(src), batch, width)
    # The forward graph (no loss): the features and the head's softmax.
    feats = cut(base, (FEATURE, PROBS))
    onnx.save(feats, f"{out_dir}/{names[0]}")
    m = append_mse(cut(base), batch, width)                 # 1
    m = version_converter.convert_version(m, 17)            # 2
    m = explicit_pads(m)                                    # 3
    m = split_asymmetric(m)                                 # 4
    m = fold_constants(shape_inference.infer_shapes(m))     # 5
    m = shape_inference.infer_shapes(m)
    onnx.checker.check_model(m)
    g = reverse(m, inputs=["x"], outputs=["loss"], prefix="adj_", layout="onnx", dim="1")
    onnx.checker.check_model(g)
    onnx.save(g, f"{out_dir}/{names[1]}")
    print("inputs", [(i.name, [d.dim_value or d.dim_param for d in i.type.tensor_type.shape.dim]) for i in g.graph.input])
    print("outputs", [(o.name, [d.dim_value or d.dim_param for d in o.type.tensor_type.shape.dim]) for o in g.graph.output])


if __name__ == "__main__":
    if sys.argv[3] == "head":
        head_adjoint(sys.argv[1], sys.argv[2])
    elif sys.argv[3] == "line":
        main(sys.argv[1], sys.argv[2], 1, int(sys.argv[4]), ("ocr_line_features.onnx", "ocr_line_grad.onnx"))
    else:
        b = int(sys.argv[3])
        main(sys.argv[1], sys.argv[2], b, int(sys.argv[4]), (f"ocr_features_b{b}.onnx", f"ocr_grad_b{b}.onnx"))
