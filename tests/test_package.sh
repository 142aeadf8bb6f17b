#!/usr/bin/env bash
# The .deb packages, end to end: cpack packages this build tree, apt-get installs the
# packages on this machine, systemd-analyze verifies the installed units, then the installed
# server (as its system user, with its installed config) and a headless installed display
# (with its installed config) follow one sentence spoken by the installed `avspeech say`, and
# the installed Python client, on the installed display engine, hears one; a speech-dispatcher
# on the system's configuration finds the installed output module and speaks through it.
# Everything is purged at the end, whatever the outcome. Needs root and dpkg (else skipped).
# Not for the sanitizer build (what we ship is the normal build): label "package".
# ctest-labels: package
set -euo pipefail

skip() { echo "SKIPPED: $*"; exit 4; }
fail() { echo "FAILED: $*"; exit 1; }

[ "$(id -u)" -eq 0 ] || skip "installing packages needs root"
command -v dpkg >/dev/null && command -v apt-get >/dev/null || skip "no dpkg/apt-get on this machine"
command -v cpack >/dev/null || skip "no cpack"

build_dir=${AVSPEECH_BUILD_DIR:-$PWD}
[ -f "$build_dir/CPackConfig.cmake" ] || fail "$build_dir has no CPackConfig.cmake (not a configured build directory)"
packages=(avspeech-speechd avspeech-cli avspeech-display avspeech-server avspeech-data)
# Marks packages this test installed, so a run killed half-way is cleaned up by the next.
marker=/var/lib/avspeech-package-test.installed

exec 9>/run/lock/avspeech-package-test.lock
flock -w 600 9 || fail "another package test holds /run/lock/avspeech-package-test.lock"

installed() { dpkg-query -W -f='${Status}\n' "$1" 2>/dev/null | grep -q 'install ok installed\|config-files'; }
purge() {
  local present=()
  for p in "${packages[@]}"; do installed "$p" && present+=("$p"); done
  if [ ${#present[@]} -gt 0 ]; then dpkg --purge "${present[@]}" >/dev/null; fi
  rm -f "$marker"
}
for p in "${packages[@]}"; do
  if installed "$p" && [ ! -f "$marker" ]; then
    skip "$p is installed on this machine; the test would remove it"
  fi
done
purge  # what a killed earlier run left behind

work=$(mktemp -d /tmp/avspeech-package-test-XXXXXX)
chmod 755 "$work"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  purge
  rm -rf "$work"
}
trap cleanup EXIT

echo "== cpack in $build_dir"
start=$SECONDS
rm -f "$build_dir"/packages/*.deb
(cd "$build_dir" && cpack --config CPackConfig.cmake -B "$build_dir/packages" >"$work/cpack.log" 2>&1) ||
  { cat "$work/cpack.log"; fail "cpack failed"; }
debs=("$build_dir"/packages/*.deb)
echo "made ${#debs[@]} packages in $((SECONDS - start)) s:"
for deb in "${debs[@]}"; do
  echo "  $(basename "$deb"): $(dpkg-deb -f "$deb" Depends)"
done
[ ${#debs[@]} -eq ${#packages[@]} ] || fail "expected ${#packages[@]} packages"

echo "== apt-get install"
touch "$marker"
DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${debs[@]}" >"$work/apt.log" 2>&1 ||
  { cat "$work/apt.log"; fail "apt-get install failed"; }
for path in /usr/bin/avspeechd /usr/bin/avspeech-display /usr/bin/avspeech \
            /usr/share/avspeech/visemes/espeak-ipa.json /usr/share/avspeech/faces/default.json \
            /usr/share/avspeech/proto/avspeech/v1/protocol.proto /usr/share/avspeech/python/avspeech_client.py \
            /usr/share/avspeech/python/avspeech_cli.py /usr/share/avspeech/python/avspeech_engine.py \
            /usr/share/avspeech/python/avspeech_display.py \
            /etc/avspeech/avspeechd.conf /etc/avspeech/avspeech-display.conf \
            /lib/systemd/system/avspeechd.service /lib/systemd/system/avspeech-display.service \
            /lib/systemd/user/avspeech-display.service \
            /usr/lib/speech-dispatcher-modules/sd_avspeech /etc/speech-dispatcher/modules/avspeech.conf; do
  [ -e "$path" ] || fail "$path was not installed"
done
dpkg-query -W -f='${Conffiles}\n' avspeech-server | grep -q /etc/avspeech/avspeechd.conf || fail "avspeechd.conf is no conffile"
dpkg-query -W -f='${Conffiles}\n' avspeech-display | grep -q /etc/avspeech/avspeech-display.conf ||
  fail "avspeech-display.conf is no conffile"
dpkg-query -W -f='${Conffiles}\n' avspeech-speechd | grep -q /etc/speech-dispatcher/modules/avspeech.conf ||
  fail "the module's avspeech.conf is no conffile"
id -nG avspeech | grep -qw audio || fail "the system user avspeech is not in the audio group"
echo "installed; user avspeech: $(id avspeech)"

echo "== systemd-analyze verify"
if command -v systemd-analyze >/dev/null; then
  systemd-analyze verify /lib/systemd/system/avspeechd.service /lib/systemd/system/avspeech-display.service \
    >"$work/verify.log" 2>&1 || { cat "$work/verify.log"; fail "systemd-analyze verify found problems"; }
  cat "$work/verify.log"
  echo "units verified"
else
  echo "no systemd-analyze here: units not verified"
fi

echo "== the installed programs speak one sentence"
# As the service runs it: its user and groups, its config; the command line wins over the
# config for the port and the audio output (no sound card in CI).
install -d -o avspeech "$work/server"
setpriv --reuid avspeech --regid avspeech --init-groups -- /usr/bin/avspeechd --config /etc/avspeech/avspeechd.conf \
  --listen 127.0.0.1:0 --port-file "$work/server/port" --output virtual 2>"$work/server.log" &
pids+=($!)
for _ in $(seq 100); do [ -s "$work/server/port" ] && break; sleep 0.1; done
[ -s "$work/server/port" ] || { cat "$work/server.log"; fail "the installed avspeechd did not start"; }
address=127.0.0.1:$(head -n1 "$work/server/port")

/usr/bin/avspeech-display --config /etc/avspeech/avspeech-display.conf --server "$address" --headless \
  --width 320 --height 240 --fps 30 --frame-log "$work/frames.jsonl" --duration 30 2>"$work/display.log" &
display_pid=$!
pids+=("$display_pid")
for _ in $(seq 100); do grep -q "connected to" "$work/display.log" && break; sleep 0.1; done
grep -q "connected to" "$work/display.log" || { cat "$work/display.log"; fail "the installed display did not connect"; }

/usr/bin/avspeech say "The installed server speaks, and the installed face follows." --server "$address" --wait \
  >"$work/say.jsonl" || { cat "$work/say.jsonl" "$work/server.log"; fail "avspeech say --wait failed"; }
utterance=$(grep -o '"utterance": *"[0-9]*"' "$work/say.jsonl" | head -n1 | grep -o '[0-9]\+')
[ -n "$utterance" ] || { cat "$work/say.jsonl"; fail "no utterance id in the answer to say"; }
grep -q FINISHED "$work/say.jsonl" || fail "the utterance did not finish"
sleep 0.5  # the display's last frames of it
kill "$display_pid"
wait "$display_pid" 2>/dev/null || true

playing=$(grep -c "\"utterance\":$utterance,.*\"state\":\"playing\"" "$work/frames.jsonl" || true)
visemes=$(grep "\"utterance\":$utterance,.*\"state\":\"playing\"" "$work/frames.jsonl" |
          grep -o '"viseme":"[^"]*"' | sort -u | grep -vc '"sil"' || true)
echo "display: $(wc -l <"$work/frames.jsonl") frames, $playing while utterance $utterance played, $visemes visemes other than sil"
[ "$playing" -gt 10 ] || { tail -n 5 "$work/frames.jsonl"; fail "the display did not follow the utterance"; }
[ "$visemes" -ge 3 ] || fail "the display's mouth did not move"

echo "== the installed Python client follows one sentence on the installed engine"
# Nothing of the build tree: the module finds the library where the package put it.
engine=$(env -u AVSPEECH_ENGINE_LIBRARY /usr/bin/python3 -c \
  'import sys; sys.path.insert(0, "/usr/share/avspeech/python"); import avspeech_engine; print(avspeech_engine.find_library())')
case "$engine" in /usr/*) ;; *) fail "the installed avspeech_engine.py did not find the installed library: $engine" ;; esac
dpkg -S "$engine" | grep -q '^avspeech-cli:' || fail "$engine is not avspeech-cli's"
env -u AVSPEECH_ENGINE_LIBRARY AVSPEECH_PYTHON_GENERATED=/usr/share/avspeech/python/generated \
  /usr/bin/python3 /usr/share/avspeech/python/avspeech_cli.py --server "$address" speak "The installed engine hears it." \
  >"$work/python.jsonl" 2>"$work/python.err" || { cat "$work/python.jsonl" "$work/python.err"; fail "the installed avspeech_cli.py speak failed"; }
heard=$(grep -c '"event":"phoneme"' "$work/python.jsonl" || true)
echo "python client: $heard phonemes heard through $engine"
[ "$heard" -ge 10 ] || { cat "$work/python.jsonl"; fail "the installed Python client heard too few phonemes"; }

echo "== speech-dispatcher finds the installed module by itself and speaks through it"
# The system's configuration (no AddModule line: modules are detected), copied only to point
# the module at this test's server; a speech-dispatcher of its own, on its own socket.
if command -v speech-dispatcher >/dev/null && command -v spd-say >/dev/null; then
  cp -r /etc/speech-dispatcher "$work/speechd"
  sed -i "s/^server = .*/server = $address/" "$work/speechd/modules/avspeech.conf"
  grep -q "^server = $address" "$work/speechd/modules/avspeech.conf" || fail "the installed avspeech.conf has no server line"
  mkdir "$work/speechd-log"
  speech-dispatcher --run-single --timeout 0 --communication-method unix_socket --socket-path "$work/speechd.sock" \
    --config-dir "$work/speechd" --log-dir "$work/speechd-log" --pid-file "$work/speechd.pid" 2>"$work/speechd.err" &
  pids+=($!)
  for _ in $(seq 100); do [ -S "$work/speechd.sock" ] && break; sleep 0.1; done
  export SPEECHD_ADDRESS="unix_socket:$work/speechd.sock"
  spd-say -O >"$work/modules.txt" 2>&1 || true
  grep -qx avspeech "$work/modules.txt" || { cat "$work/modules.txt" "$work/speechd.err"; fail "speech-dispatcher did not find sd_avspeech"; }
  timeout 30 spd-say -w -o avspeech "The desktop speaks through the installed module." ||
    { cat "$work/speechd-log"/*; fail "spd-say through the installed module failed"; }
  grep -q "connected to" "$work/speechd-log/avspeech.log" || { cat "$work/speechd-log"/*; fail "the module did not reach avspeechd"; }
  echo "speech-dispatcher lists: $(tr '\n' ' ' <"$work/modules.txt"); spd-say -w through avspeech: done"
  unset SPEECHD_ADDRESS
else
  echo "no speech-dispatcher here: the module was installed, not run"
fi

echo "== purge"
cleanup
trap - EXIT
for path in /usr/bin/avspeechd /etc/avspeech /usr/share/avspeech /lib/systemd/system/avspeechd.service \
            /usr/lib/speech-dispatcher-modules/sd_avspeech /etc/speech-dispatcher/modules/avspeech.conf; do
  [ ! -e "$path" ] || fail "$path is still there after the purge"
done
! getent passwd avspeech >/dev/null || fail "the user avspeech is still there after the purge"
echo "purged: nothing of avspeech is left"
