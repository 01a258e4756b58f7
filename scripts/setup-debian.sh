#!/usr/bin/env bash
# Installs, as root with apt-get, every Debian 12 package ejectid needs to
# build, test and run its demo. Only what is missing is installed, and
# `apt-get update` runs only then, so a second run is fast and offline.
set -euo pipefail

packages=(
  build-essential cmake ccache
  libceres-dev libeigen3-dev libgoogle-glog-dev libgflags-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libopencv-dev ffmpeg gnuplot-nox
  libavcodec-dev libavformat-dev libavutil-dev pkgconf  # the film writer (footage/film_writer.cc)
  libssl-dev                # SHA-256 of the inputs, for the report's traceability
  clang libclang-rt-14-dev  # fuzzing (libFuzzer) and the sanitizer build
  chromium                  # headless screenshot of the HTML report in a test
  python3-numpy python3-scipy python3-yaml  # the independent physics oracle (tests/oracle)
  python3-opencv            # the independent film renderer (tests/oracle/film, OracleFilm test)
)

# One dpkg query for all: a package counts only when fully installed.
installed="$(dpkg-query -W -f='${Package} ${Status}\n' "${packages[@]}" 2>/dev/null |
  awk '$NF == "installed" && $(NF-1) == "ok" {print $1}')" || true
missing=()
for p in "${packages[@]}"; do
  grep -qx "$p" <<<"$installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup-debian: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "setup-debian: missing ${missing[*]}; run as root (sudo bash $0)" >&2
  exit 1
fi
echo "setup-debian: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends "${missing[@]}"
