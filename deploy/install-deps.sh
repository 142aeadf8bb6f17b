#!/usr/bin/env bash
# Installs every Debian 12 package avspeech needs to build, test and run.
# Idempotent and non-interactive: packages already present are skipped, so
# running it twice costs one dpkg query.
set -euo pipefail

packages=(
  # build
  build-essential cmake pkg-config
  # Ninja and lld: faster builds and links than make and GNU ld (deploy/run-tests.sh, docs/ci.md)
  ninja-build lld
  # libraries
  libboost-dev libboost-program-options-dev
  libprotobuf-dev protobuf-compiler
  libespeak-ng-dev espeak-ng-data espeak-ng
  portaudio19-dev libasound2-dev
  libsdl2-dev libsdl2-ttf-dev libsdl2-image-dev fonts-dejavu-core
  catch2
  libmosquitto-dev
  # the display engine reads the protocol's JSON with it: header-only, so the same parser
  # compiles natively and to WebAssembly (client/engine/)
  nlohmann-json3-dev
  # stb_image: decodes a photo face's PNG or JPEG in the display engine, header-only, so the
  # native display and the WebAssembly one decode the same pixels (client/display/rgba_image.cpp)
  libstb-dev
  # aubio: the pitch of the server's own speech, for the timeline's prosody track (a
  # well-tested detector rather than one of our own; common/speech_engine/synthesis/), linked
  # from its static archive over FFTW (libfftw3-dev): its shared library loads FFmpeg and more
  libaubio-dev libfftw3-dev
  # lip sync for audio from elsewhere (common/speech_engine/listen/): libsamplerate converts the
  # incoming audio's rate to the sink's; PocketSphinx with its en-us models recognizes phones
  # when no transcript comes with the audio; festival and three of its US English voices speak
  # the tests' and the benchmark's audio, with the time of each phone as ground truth
  libsamplerate0-dev libpocketsphinx-dev libsphinxbase-dev pocketsphinx-en-us
  festival festvox-kallpc16k festvox-kdlpc16k festvox-us-slt-hts
  # io_uring: the server sends a broadcast to all its clients in one system call
  liburing-dev
  # runtime sound and display for machines without hardware
  pulseaudio pulseaudio-utils libasound2-plugins alsa-utils
  xvfb
  # tests and benchmarks; clang and its libFuzzer runtime for fuzz/run-fuzzers.sh
  python3-protobuf sox netcat-openbsd gnuplot-nox util-linux clang libclang-rt-14-dev
  # fleet tests and benchmark: a real broker, its tools, and the Python client's MQTT library
  mosquitto mosquitto-clients python3-paho-mqtt
  # Home Assistant discovery test (tests/test_home_assistant.cpp): its configs checked against
  # a JSON schema of HA's documented fields, and its templates rendered with Jinja2, as HA
  # renders them, by /usr/bin/python3 (tests/scripts/home_assistant_check.py)
  python3-jsonschema python3-jinja2
  # the browser display: emscripten compiles its face to WebAssembly (its JS optimizer needs
  # Debian's acorn), chromium runs it in the tests and benchmark, node (with its npm) drives it
  emscripten node-acorn binaryen chromium nodejs
  # packages: cpack's dpkg-shlibdeps, the install test's unit checks and maintainer scripts
  dpkg-dev systemd adduser
  # the speech-dispatcher module's tests and benchmark: the real daemon, its clients (spd-say,
  # python3-speechd) and its own eSpeak NG module to compare with
  speech-dispatcher python3-speechd speech-dispatcher-espeak-ng
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

install_browser_tests() { bash "$(dirname "$0")/install-browser-tests.sh"; }

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  install_browser_tests
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
install_browser_tests
