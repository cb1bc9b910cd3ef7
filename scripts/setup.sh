#!/usr/bin/env bash
# Installs what cvomni needs to build and test: Debian packages and a Python venv (.venv) with pip packages.
# Idempotent and quiet when everything is already there.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

DEB_PKGS=(build-essential cmake ninja-build pkg-config git
  libopencv-dev libeigen3-dev libembree-dev libopenimageio-dev openimageio-tools libtbb-dev
  libgtest-dev libbenchmark-dev libceres-dev libatlas-base-dev nlohmann-json3-dev libcli11-dev libtinyobjloader-dev
  python3 python3-dev python3-venv clang libclang-rt-14-dev ccache)

missing=()
for p in "${DEB_PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# Python: a venv of the project's own (plain Debian refuses system-wide pip installs).
PY="${PYTHON:-python3}"
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
  echo "setup: creating $venv"
  "$PY" -m venv "$venv"
fi
req="$here/python/requirements-dev.txt"
stamp="$venv/.req-stamp"
if [ ! -f "$stamp" ] || ! cmp -s "$req" "$stamp"; then
  echo "setup: installing Python packages into $venv"
  "$venv/bin/python" -m pip install -q --upgrade pip
  # opencv-contrib-python-headless provides cv2 (with cv2.omnidir): the plain wheel beside it would shadow it.
  if "$venv/bin/python" -m pip show -q opencv-python-headless >/dev/null 2>&1; then
    "$venv/bin/python" -m pip uninstall -q -y opencv-python-headless
    # both wheels write cv2/: reinstall the contrib one over what the uninstall removed
    "$venv/bin/python" -m pip install -q --force-reinstall --no-deps opencv-contrib-python-headless
  fi
  "$venv/bin/python" -m pip install -q -r "$req"
  cp "$req" "$stamp"
fi
