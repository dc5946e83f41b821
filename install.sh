#!/usr/bin/env bash
# Installs mjfinger and everything it needs on a fresh Debian machine (root, Python >= 3.11, pip).
#   bash install.sh          system libraries for off-screen rendering + mjfinger (the main job's dependencies only)
#   bash install.sh --all    the same plus every optional feature: SALib (Sobol/Morris sweeps), Dask (batch
#                            --engine dask), pyarrow (cases.parquet), OpenSim (export checked against OpenSim)
#   bash install.sh --test   the same as --all plus the test tools (pytest, hypothesis, ruff)
set -euo pipefail
cd "$(dirname "$0")"

# Off-screen OpenGL for video: EGL on Mesa (software rendering on a CPU-only machine)
# and OSMesa as the fallback. Skipped when already present or when not root.
GL_PACKAGES="libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0 libosmesa6"
missing=""
if command -v dpkg-query >/dev/null 2>&1; then
  for p in $GL_PACKAGES; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing="$missing $p"
  done
fi
if [ -n "$missing" ]; then
  if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
    echo "install.sh: installing system packages:$missing"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $missing >/dev/null
  else
    echo "install.sh: warning: missing$missing (need root and apt-get); videos will be skipped" >&2
  fi
fi

extras=""
case "${1:-}" in
  "") ;;
  --all) extras="[sensitivity,dask,parquet,opensim]" ;;
  --test) extras="[test]" ;;
  *) echo "install.sh: error: unknown option '$1'; expected --all or --test" >&2; exit 2 ;;
esac
python3 -m pip install --disable-pip-version-check -q -e ".${extras}"
echo "install.sh: mjfinger installed ($(python3 -c 'import mjfinger; print(mjfinger.__version__)'))"
