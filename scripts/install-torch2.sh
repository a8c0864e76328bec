#!/usr/bin/env bash
# Installs PyTorch's libtorch 2.x for the second build (scripts/build-torch2.sh): `pip install torch`
# into python3 (or $PYTHON), and, when that torch is a CUDA build (the default wheel), the CUDA
# compiler pieces its CMake config needs (nvcc, its headers and NVVM) from PyPI's cuda-toolkit, at
# the version the torch wheel itself pulled in. No GPU or driver is needed: they only compile.
# Nothing is installed when everything is there already.
set -euo pipefail
python="${PYTHON:-python3}"
pip() { "$python" -m pip install --quiet --disable-pip-version-check "$@"; }

if ! "$python" -c 'import torch' 2>/dev/null; then
  echo "install-torch2: pip install torch (a few GB with the CUDA libraries)"
  pip torch
fi
cuda="$("$python" -c 'import torch; print(torch.version.cuda or "")' 2>/dev/null)"
if [ -z "$cuda" ]; then
  echo "install-torch2: torch $("$python" -c 'import torch; print(torch.__version__)') is a CPU build; no CUDA toolkit needed"
  exit 0
fi
# The wheel depends on the cuda-toolkit meta-package (runtime libraries); its nvcc / crt / nvvm
# extras at the same version give a compiler that matches the runtime headers exactly.
toolkit="$("$python" -m pip show cuda-toolkit 2>/dev/null | sed -n 's/^Version: //p')"
if [ -z "$toolkit" ]; then
  echo "install-torch2: error: torch $cuda has no cuda-toolkit package beside it; set CUDA_HOME to a CUDA $cuda toolkit" >&2
  exit 1
fi
if ! "$python" -c 'import importlib.metadata as m; [m.version(p) for p in ("nvidia-cuda-nvcc", "nvidia-cuda-crt", "nvidia-nvvm")]' 2>/dev/null; then
  echo "install-torch2: pip install cuda-toolkit[nvcc,crt,nvvm]==$toolkit (CUDA compiler, compile and link only)"
  pip "cuda-toolkit[nvcc,crt,nvvm,cudart]==$toolkit"
fi
echo "install-torch2: done (torch $("$python" -c 'import torch; print(torch.__version__)'))"
