#!/usr/bin/env python3
"""Compares a `texture debug run ... -o OUT` file with its reference case (issue 16's CUDA check).

Every tensor of OUT that the case also holds is compared with max |out - case|. In fp32 each must
be within the case's own tolerance (metadata "atol.NAME", as the C++ fixture tests use it);
names without a tolerance are reported only. For fp16 / bf16 the errors are printed (measured,
not judged). Exit 1 when an fp32 comparison fails. Needs numpy and safetensors (both in the GPU
machine's image)."""
import argparse
import json
import struct
import sys

import numpy as np
from safetensors.numpy import load_file


def metadata(path):
    with open(path, "rb") as f:
        (n,) = struct.unpack("<Q", f.read(8))
        return json.loads(f.read(n)).get("__metadata__", {}) or {}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("case")
    ap.add_argument("--dtype", default="fp32")
    ap.add_argument("--label", default="")
    a = ap.parse_args()
    out, ref, meta = load_file(a.out), load_file(a.case), metadata(a.case)
    ok, rows = True, []
    for name in sorted(out):
        if name not in ref:
            continue
        x, y = out[name].astype(np.float64), ref[name].astype(np.float64)
        if x.shape != y.shape:
            rows.append(f"{name}: shape {x.shape} vs {y.shape}")
            ok = False
            continue
        err = float(np.max(np.abs(x - y))) if x.size else 0.0
        tol = meta.get("atol." + name)
        verdict = ""
        if tol is not None:
            tol = float(tol)
            if a.dtype == "fp32":
                verdict = "ok" if err <= tol else "FAIL"
                ok &= err <= tol
            else:
                verdict = f"{err / tol:.1f}x atol" if tol > 0 else ""
        rows.append(f"{name}: max err {err:.3g}" + (f" (atol {tol:.3g}) {verdict}" if tol is not None else ""))
    print(f"[{a.dtype}] {a.label}: " + ("PASS" if ok else "FAIL") + " | " + "; ".join(rows))
    return 0 if ok or a.dtype != "fp32" else 1


if __name__ == "__main__":
    sys.exit(main())
