#!/usr/bin/env bash
# bench/torch_venv.sh VENV_DIR
#
# Makes a Python virtual environment for bench/torch_train_step.py (the PyTorch-CPU peer of
# skirt's fine-stage training step): torch from PyPI, used on the CPU only, plus numpy and scipy.
#
# Why this is not a plain `pip install torch`: only PyPI is reachable (no CPU-only wheel index),
# and PyPI's Linux x86_64 torch wheel is a CUDA build that declares some 2-3 GB of nvidia-*,
# cuda-* and triton packages. This script installs torch with --no-deps and its pure-Python
# requirements by name. The wheel's own libraries (libtorch_cpu.so with MKL and oneDNN, the CPU
# kernels every PyPI user runs) are untouched, but they are linked against the CUDA libraries
# (libcudart, libcublas, libcudnn, ...), so `import torch` fails without them. For each CUDA
# library a torch library links, the script builds a small stub with the same soname, exporting
# the symbols (and symbol versions) torch imports from it, into torch/lib, which the libraries'
# RPATH ($ORIGIN) searches before the system's. A stub function returns an error (100, "no
# device"); cudaGetDeviceCount reports 0 devices, so torch.cuda.is_available() is False. Nothing
# on the CPU path calls them. The stubs also shadow any real CUDA installation on the machine,
# so the venv behaves the same everywhere. Needs gcc, readelf and nm (binutils).
#
# Idempotent: a VENV_DIR whose python already imports torch (CPU only), numpy and scipy is left
# as it is. TORCH_VERSION=x.y.z pins torch (default: the newest on PyPI).
set -euo pipefail

if [ $# -ne 1 ]; then
    echo "usage: $0 VENV_DIR" >&2
    exit 2
fi
venv=$1
py="$venv/bin/python"

check() {
    "$py" - <<'EOF'
import torch, numpy, scipy
c = torch.randn(3) @ torch.randn(3)
assert torch.isfinite(c)
assert not torch.cuda.is_available()
# No real CUDA library may be mapped: only the stubs in torch/lib.
import os
tlib = os.path.realpath(os.path.join(os.path.dirname(torch.__file__), "lib"))
with open("/proc/self/maps") as f:
    maps = {line.split()[-1] for line in f if "/" in line}
bad = [m for m in maps if os.path.basename(m).startswith(("libcu", "libnv", "libnccl"))
       and not os.path.realpath(m).startswith(tlib)]
assert not bad, f"real CUDA libraries loaded: {bad}"
print(f"torch {torch.__version__} (CPU only: cuda available = {torch.cuda.is_available()}), "
      f"numpy {numpy.__version__}, scipy {scipy.__version__}")
EOF
}

if [ -x "$py" ] && check 2>/dev/null; then
    echo "torch_venv: $venv already has torch; nothing to do"
    exit 0
fi

for tool in gcc readelf nm; do
    command -v "$tool" >/dev/null || { echo "torch_venv: needs $tool" >&2; exit 1; }
done

start=$(date +%s)
# shellcheck source=bench/venv_common.sh
source "$(dirname "$0")/venv_common.sh"
make_venv torch_venv "$venv"
pip_in=("$py" -m pip install --quiet --no-cache-dir)

torch_spec=torch
if [ -n "${TORCH_VERSION:-}" ]; then
    torch_spec="torch==$TORCH_VERSION"
fi
"${pip_in[@]}" --no-deps "$torch_spec"

# torch's own requirements, less the nvidia-*, cuda-* and triton ones.
mapfile -t req_list < <("$py" - <<'EOF'
from importlib.metadata import requires
for r in requires("torch") or []:
    spec, _, marker = r.partition(";")
    if "extra ==" in marker:
        continue
    name = spec.strip()
    base = name
    for stop in "<>=!~ ([":
        base = base.split(stop)[0]
    if base.lower().startswith(("nvidia", "triton", "cuda")):
        continue
    print(name)
EOF
)
"${pip_in[@]}" "${req_list[@]}" numpy scipy

# CUDA stubs (see the header).
"$py" - <<'EOF'
import os, re, subprocess, sys, tempfile
import importlib.util

tdir = os.path.dirname(importlib.util.find_spec("torch").origin)
tlib = os.path.join(tdir, "lib")
made = os.path.join(tlib, "CUDA_STUBS.txt")  # stubs of an earlier run are made again
old = set(open(made).read().split()[1:]) if os.path.exists(made) else set()
own = set(os.listdir(tlib)) - old
elfs = []
for root, _, files in os.walk(tdir):
    elfs += [os.path.join(root, f) for f in files if re.search(r"\.so(\.\d+)*$", f)]

def run(*args):
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout

stub_re = re.compile(r"^lib(cu|nv|nccl)")
needed = {e: re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", run("readelf", "-d", "-W", e))
          for e in elfs}
targets = sorted({n for ns in needed.values() for n in ns if stub_re.match(n) and n not in own})
if not targets:
    sys.exit(0)

# Symbols defined by everything torch loads that is not stubbed (its own libraries, libc, ...).
defined = set()
paths = set(elfs)
for e in elfs:
    for line in run("ldd", e).splitlines():
        m = re.match(r"\s*(\S+) => (/\S+)", line)
        if m and not (stub_re.match(m.group(1)) and m.group(1) not in own):
            paths.add(m.group(2))
for p in paths:
    for line in run("nm", "-D", "--defined-only", p).splitlines():
        parts = line.split()
        if len(parts) >= 3:
            defined.add(parts[2].split("@")[0])

# stubs[soname][version or None] = {symbol: is_object}
stubs = {t: {} for t in targets}
for e in elfs:
    verneed, cur = {}, None
    for line in run("readelf", "-V", "-W", e).splitlines():
        m = re.search(r"File: (\S+)", line)
        if m:
            cur = m.group(1)
            continue
        m = re.search(r"Name: (\S+)\s+Flags: \S+\s+Version: (\d+)", line)
        if m and cur:
            verneed[int(m.group(2))] = (cur, m.group(1))
    mine = [t for t in needed[e] if t in stubs]
    for line in run("readelf", "--dyn-syms", "-W", e).splitlines():
        f = line.split()
        if len(f) < 8 or f[6] != "UND" or f[4] == "LOCAL":
            continue
        obj = f[3] == "OBJECT"
        name = f[7]
        m = re.match(r"(.+?)@(\S+)(?: \((\d+)\))?$", " ".join(f[7:]))
        if m:
            name = m.group(1)
            idx = int(m.group(3)) if m.group(3) else None
            lib, ver = verneed.get(idx, (None, m.group(2)))
            if lib in stubs:
                stubs[lib].setdefault(ver, {})[name] = obj
            continue
        if f[4] == "GLOBAL" and name not in defined:
            for t in mine:  # unversioned and defined nowhere: from one of its stubbed libraries
                stubs[t].setdefault(None, {})[name] = obj

msg = "CUDA stub: this torch is CPU-only (bench/torch_venv.sh)"
for soname, vers in stubs.items():
    syms = {s: o for v in vers.values() for s, o in v.items()}
    src = ['static const char kMsg[] = "%s";' % msg]
    for i, (s, obj) in enumerate(sorted(syms.items())):
        label = '__asm__("%s")' % s
        if obj:
            src.append("char v%d[256] %s __attribute__((visibility(\"default\")));" % (i, label))
        elif s in ("cudaGetDeviceCount", "cuDeviceGetCount"):
            src.append("int f%d(int* n) %s; int f%d(int* n) { if (n) *n = 0; return 100; }"
                       % (i, label, i))
        elif re.search(r"(Error|Status)(String|Name)$", s):
            src.append("const char* f%d(void) %s; const char* f%d(void) { return kMsg; }"
                       % (i, label, i))
        else:
            src.append("int f%d(void) %s; int f%d(void) { return 100; }" % (i, label, i))
    with tempfile.TemporaryDirectory() as tmp:
        c = os.path.join(tmp, "stub.c")
        open(c, "w").write("\n".join(src) + "\n")
        cmd = ["gcc", "-shared", "-fPIC", "-O0", "-w", "-o", os.path.join(tlib, soname), c,
               "-Wl,-soname," + soname]
        named = [v for v in vers if v is not None]
        if named:
            script = os.path.join(tmp, "ver.map")
            nodes = []
            for j, v in enumerate(named):
                body = sorted(vers[v]) + (sorted(vers.get(None, {})) if j == 0 else [])
                nodes.append("%s { global: %s; };" % (v, "; ".join(body)))
            open(script, "w").write("\n".join(nodes) + "\n")
            cmd.append("-Wl,--version-script=" + script)
        subprocess.run(cmd, check=True)
    print(f"torch_venv: stub {soname} ({len(syms)} symbols)")
with open(made, "w") as f:
    f.write("stubs: " + "\n".join(targets) + "\n")  # CUDA stubs made by skirt's bench/torch_venv.sh
EOF

check
end=$(date +%s)
echo "torch_venv: made $venv in $((end - start)) s, $(du -sh "$venv" | cut -f1)"
