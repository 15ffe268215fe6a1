#!/usr/bin/env bash
# Installs the Debian/Ubuntu packages the build needs, when any are missing.
# As root it runs apt-get itself (one `apt-get update`, then one install);
# otherwise it uses passwordless sudo if there is one, or prints the exact
# command to run and fails.
set -euo pipefail

packages=(cmake ninja-build g++ make pkg-config
          nlohmann-json3-dev libtinyobjloader-dev libstb-dev libopenexr-dev libgtest-dev libbenchmark-dev
          libopenmpi-dev openmpi-bin)

if ! command -v dpkg-query >/dev/null 2>&1; then
    echo "install-deps: not a Debian/Ubuntu system; make sure these are installed: ${packages[*]}" >&2
    exit 0
fi

missing=()
for p in "${packages[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}" >&2
if [ "$(id -u)" -eq 0 ]; then
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y "${missing[@]}"
elif command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
    sudo apt-get update
    sudo DEBIAN_FRONTEND=noninteractive apt-get install -y "${missing[@]}"
else
    echo "install-deps: missing packages; install them with:" >&2
    echo "  sudo apt-get install -y ${missing[*]}" >&2
    exit 1
fi
