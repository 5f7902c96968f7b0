#!/bin/sh
# Installs every build and test dependency of Ultramesh from Debian 12 packages.
# Safe to run again: apt-get skips what is already there. Needs root (or sudo).
set -eu
PACKAGES="build-essential cmake ninja-build ccache pkg-config git
  qtbase5-dev qttools5-dev libqt5svg5-dev qt5-image-formats-plugins
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev libeigen3-dev
  libvtk9-dev libvtk9-qt-dev
  libhdf5-dev hdf5-tools libtiff-dev libpng-dev zlib1g-dev
  libpugixml-dev nlohmann-json3-dev libcli11-dev libpolyclipping-dev liblbfgs-dev voro++-dev
  libopenmpi-dev openmpi-bin
  libgtest-dev libgmock-dev
  tetgen
  xvfb xauth libgl1-mesa-dri
  python3-h5py python3-numpy python3-neuron python3-vtk9"
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
missing=""
for p in $PACKAGES; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "setup: installing$missing" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
else
  echo "setup: all Debian packages present" >&2
fi
