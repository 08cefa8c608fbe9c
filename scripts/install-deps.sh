#!/usr/bin/env bash
# Installs the Debian 12 packages wiser needs to build, test and run, if any
# is missing, and the packages named as arguments (scripts/fuzz.sh names its
# compiler). Run as root (or with sudo available). Safe to re-run.
set -euo pipefail

packages=(
  cmake g++ make pkg-config git
  libsimbody-dev libeigen3-dev liburdfdom-dev libconsole-bridge-dev
  libosmesa6-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-videoio-dev
  nlohmann-json3-dev libyaml-cpp-dev
  libfreetype-dev fonts-noto-color-emoji fonts-dejavu-core
  # HarfBuzz shapes emoji sequences (flags, keycaps, ZWJ sequences) into one glyph for pictures.
  libharfbuzz-dev
  libhdf5-dev libdeflate-dev
  libboost-dev libmsgpack-cxx-dev libssl-dev
  libpcl-dev
  libgtest-dev libgmock-dev
  chromium
  python3-h5py python3-numpy python3-msgpack python3-websockets
  # the Python module wiser (python/, docs/python.md): pybind11 and the headers it builds against
  pybind11-dev python3-dev
  python3-torch python3-tqdm
  # python3-torch multiplies matrices through libblas.so.3; with OpenBLAS behind it instead of the
  # reference BLAS, the chunk policy trains 4.5 times faster (docs/training.md).
  libopenblas0-openmp
  # LibTorch for the mini scoring backend: the same 1.13.1 as python3-torch, which exports its
  # weights (docs/scoring.md).
  libtorch-dev
  # wiser-mini's public knowledge (mini/knowledge.py): CLDR emoji and country names, emoji
  # lists, WordNet, GCIDE definitions, X11 colour names; matplotlib draws its loss curve.
  unicode-cldr-core unicode-data wordnet-base dict-gcide x11-common fontconfig python3-matplotlib
  slurm-wlm munge
  # The yardstick of `wiser bench sim --peer mujoco`, so the suite runs it too: a build that finds
  # its headers compiles the peer, which loads libmujoco.so at run time; evaluations never use it.
  libmujoco-dev
  # `wiser export` (docs/datasets.md): the Parquet footer through Thrift's compact protocol, mp4
  # through FFmpeg's libraries, tf.train.Example through protobuf; ffprobe and python3-protobuf
  # are the independent readers of its tests (the Parquet readers come from npm).
  libthrift-dev libavcodec-dev libavformat-dev libavutil-dev libswscale-dev
  libprotobuf-dev protobuf-compiler python3-protobuf python3-crc32c python3-pil ffmpeg nodejs
  "$@"
)
# npm for the export test's Parquet readers; a Node.js that ships its own npm needs no package.
if ! command -v npm > /dev/null; then packages+=(npm); fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present" >&2
  exit 0
fi
echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
