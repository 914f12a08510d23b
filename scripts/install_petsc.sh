#!/usr/bin/env bash
# Install the optional PETSc backend (staticdem[petsc]) on a Debian machine, as root.
#
#   1. libpetsc-real-dev from Debian (PETSc 3.18 with OpenMPI; brings mpirun)
#   2. cython<3, setuptools, wheel in the Python environment
#   3. petsc4py built against the Debian PETSc (PETSC_DIR = its x86_64-linux-gnu-real
#      folder, PETSC_ARCH empty), without build isolation (~3 min on 2 cores)
#
# Idempotent: each step is skipped when already done. Fails loudly (set -euo pipefail).
# Usage: scripts/install_petsc.sh [PYTHON]   (default: .venv/bin/python, else python3)
set -euo pipefail
cd "$(dirname "$0")/.."

PY="${1:-}"
if [ -z "$PY" ]; then
    if [ -x .venv/bin/python ]; then PY=.venv/bin/python; else PY=python3; fi
fi
say() { echo "[install_petsc] $*"; }
die() { echo "[install_petsc] ERROR: $*" >&2; exit 1; }
t0=$(date +%s)

# --- 1. PETSc from Debian ---
if dpkg -s libpetsc-real-dev >/dev/null 2>&1; then
    say "libpetsc-real-dev already installed ($(dpkg-query -W -f='${Version}' libpetsc-real-dev))"
else
    command -v apt-get >/dev/null || die "apt-get not found: this script is for Debian"
    [ "$(id -u)" = 0 ] || die "apt-get install needs root"
    say "apt-get update && apt-get install -y libpetsc-real-dev"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q
    apt-get install -y -q --no-install-recommends libpetsc-real-dev openmpi-bin
fi
command -v mpirun >/dev/null || die "mpirun not on PATH after installing libpetsc-real-dev"
say "mpirun: $(command -v mpirun)"

# PETSC_DIR: the x86_64-linux-gnu-real (or <arch>-real) folder of the Debian package
PETSC_DIR=""
for pkg in $(dpkg-query -W -f='${Package}\n' 'libpetsc-real3*-dev' 2>/dev/null); do
    PETSC_DIR=$(dpkg -L "$pkg" | grep -E '/[a-z0-9_]+-linux-gnu-real$' | head -n1 || true)
    [ -n "$PETSC_DIR" ] && break
done
[ -n "$PETSC_DIR" ] && [ -d "$PETSC_DIR/include" ] || die "cannot find the Debian PETSc folder (PETSC_DIR)"
PETSC_VERSION=$(grep -E '#define PETSC_VERSION_(MAJOR|MINOR|SUBMINOR) ' "$PETSC_DIR/include/petscversion.h" \
    | awk '{print $3}' | paste -sd.)
say "PETSC_DIR=$PETSC_DIR (PETSc $PETSC_VERSION), PETSC_ARCH empty"
export PETSC_DIR PETSC_ARCH=""

# --- 2 and 3. petsc4py of the same version ---
have=$("$PY" -c "import petsc4py; print(petsc4py.__version__)" 2>/dev/null || true)
if [ "$have" = "$PETSC_VERSION" ]; then
    say "petsc4py $have already installed in $PY"
else
    say "pip install 'cython<3' setuptools wheel"
    "$PY" -m pip install --quiet "cython<3" setuptools wheel
    say "pip install --no-build-isolation petsc4py==$PETSC_VERSION (a few minutes)"
    "$PY" -m pip install --no-build-isolation "petsc4py==$PETSC_VERSION"
fi

# --- verify: serial import, and 2 ranks ---
"$PY" -c "from petsc4py import PETSc; print('[install_petsc] petsc4py OK, PETSc', PETSc.Sys.getVersion())"
mpirun --allow-run-as-root --oversubscribe -n 2 "$PY" -c \
    "from petsc4py import PETSc; c=PETSc.COMM_WORLD; assert c.getSize()==2, c.getSize(); c.barrier(); print('[install_petsc] rank', c.getRank(), 'of', c.getSize(), 'OK')" \
    || die "mpirun -n 2 with petsc4py failed"
say "done in $(( $(date +%s) - t0 )) s"
