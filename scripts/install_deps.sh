#!/usr/bin/env bash
# Installs the Debian 12 packages the package needs (idempotent: quick when all are there).
set -euo pipefail
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
export DEBIAN_FRONTEND=noninteractive

PKGS=(
  build-essential cmake pkg-config
  ros-core-dev catkin libnodeletlib-dev libnodeletlib-tools libnodelet-dev
  libsimbody-dev liburdfdom-dev liburdf-dev liburdfdom-tools libtf2-ros-dev libtf2-eigen-dev
  libtf2-geometry-msgs-dev libeigen3-dev python3-rostest librostest-dev python3-nose
  python3-dynamic-reconfigure libdynamic-reconfigure-config-init-mutex-dev
  ros-geometry-msgs ros-sensor-msgs ros-std-msgs ros-visualization-msgs ros-std-srvs
  libstd-srvs-dev
  libkdl-parser-dev liborocos-kdl-dev libdiagnostic-updater-dev
  python3-roslaunch rosbash python3-rosnode python3-rostopic python3-rosparam
  ros-robot-state-publisher catkin-lint python3-tf2-ros python3-rosunit
  python3-sensor-msgs python3-std-msgs python3-geometry-msgs python3-diagnostic-msgs python3-std-srvs
  liburdfdom-tools
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev librosbag-dev python3-rosbag
  python3-numpy python3-matplotlib python3-yaml
  rviz librviz-dev tf2-tools xvfb libgl1-mesa-dri python3-pil
  libinteractive-markers-dev python3-interactive-markers python3-visualization-msgs
  slurm-wlm slurm-client munge
)

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[install_deps] installing: ${missing[*]}"
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
