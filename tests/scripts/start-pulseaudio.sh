#!/usr/bin/env bash
# Starts a private PulseAudio server whose default sink is a null sink, for tests and CI
# on machines without a sound card, unless it is already running. Idempotent and
# non-interactive; works as root with no login or D-Bus session.
#
# The server is private: it listens only on its own socket in $AVSPEECH_PULSE_DIR
# (default /tmp/avspeech-pulse-<uid>), so it never touches (or switches the default sink
# of) a desktop user's PulseAudio. Clients find it through environment variables:
#
#   PULSE_SERVER=unix:<dir>/native   libpulse clients (pactl, parec, paplay) and ALSA's
#                                    pulse plugin, hence PortAudio's ALSA "default" device
#   PULSE_COOKIE=<dir>/cookie        optional: the socket accepts anonymous clients; this
#                                    only keeps libpulse from creating ~/.config/pulse/cookie
#   ALSA_CONFIG_PATH=...             only printed when this system's ALSA configuration does
#                                    not already route "default" to PulseAudio
#
# ALSA: Debian's pulseaudio package ships /etc/alsa/conf.d/99-pulse.conf, a hook that
# makes pcm.default / ctl.default the pulse plugin whenever a PulseAudio server is
# reachable (here: through PULSE_SERVER). The script checks that it works; if it does not,
# it writes a private configuration into <dir> and prints the ALSA_CONFIG_PATH that
# selects it. Nothing is ever written outside <dir>.
#
# Output: one line on stdout, "start-pulseaudio: ok: ... export VAR=value ...", or one
# line on stderr, "start-pulseaudio: FAILED: <reason>", and a non-zero exit status.
# With --print-env, stdout carries only "export VAR=value" lines for eval and the status
# line goes to stderr:   eval "$(tests/scripts/start-pulseaudio.sh --print-env)"
#
# Settings (environment): AVSPEECH_PULSE_DIR (as above), AVSPEECH_PULSE_SINK (sink name,
# default avspeech_null). The server runs until killed (it refuses "pactl exit"):
#   kill "$(cat <dir>/pid)"
set -uo pipefail

print_env=0
case "${1:-}" in
  "") ;;
  --print-env) print_env=1 ;;
  -h|--help) sed -n '2,/^set /{/^#/s/^# \{0,1\}//p}' "$0"; exit 0 ;;
  *) echo "start-pulseaudio: FAILED: unknown argument \"$1\" (see --help)" >&2; exit 2 ;;
esac

dir="${AVSPEECH_PULSE_DIR:-/tmp/avspeech-pulse-$(id -u)}"
sink="${AVSPEECH_PULSE_SINK:-avspeech_null}"
socket="$dir/native"
case "$dir$sink" in
  *[[:space:]]*) echo "start-pulseaudio: FAILED: AVSPEECH_PULSE_DIR and AVSPEECH_PULSE_SINK must not contain spaces" >&2; exit 2 ;;
esac

fail() {
  echo "start-pulseaudio: FAILED: $*" >&2
  exit 1
}

for tool in pulseaudio pactl flock timeout; do
  command -v "$tool" >/dev/null 2>&1 || fail "\"$tool\" is not installed (deploy/install-deps.sh installs pulseaudio, pulseaudio-utils)"
done

# PulseAudio insists that its runtime directory belongs to us and is private.
mkdir -p -m 700 "$dir" 2>/dev/null || fail "cannot create $dir"
[ -O "$dir" ] || fail "$dir belongs to another user; set AVSPEECH_PULSE_DIR"
chmod 700 "$dir" || fail "cannot chmod $dir"

# Concurrent callers (parallel tests) wait for each other instead of racing two daemons.
exec 9>"$dir/lock" || fail "cannot create $dir/lock"
timeout 60 flock 9 || fail "timed out waiting for the lock $dir/lock"

# Everything the daemon and its clients need, confined to $dir.
export PULSE_SERVER="unix:$socket"
export PULSE_COOKIE="$dir/cookie"
export PULSE_RUNTIME_PATH="$dir"
export PULSE_STATE_PATH="$dir/state"
unset PULSE_SINK PULSE_SOURCE

reachable() { timeout 5 pactl info >/dev/null 2>&1; }

how="already running"
if ! reachable; then
  how="started"
  # Whatever is left from an earlier run (a killed daemon) is stale now.
  # (A killed daemon may linger as a zombie until init reaps it: that one is gone.)
  pid="$(cat "$dir/pid" 2>/dev/null || true)"
  if [ -n "$pid" ] && [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "pulseaudio" ] &&
      [ "$(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null)" != "Z" ]; then
    fail "a PulseAudio (pid $pid) owns $dir but does not answer on $socket (see $dir/pulseaudio.log)"
  fi
  rm -f "$dir/pid" "$socket"
  mkdir -p -m 700 "$PULSE_STATE_PATH"
  # -n: no system default.pa (no hardware detection, no D-Bus, no X11 modules).
  cat >"$dir/default.pa" <<EOF
load-module module-native-protocol-unix socket=$socket auth-anonymous=1 auth-cookie-enabled=0
load-module module-null-sink sink_name=$sink sink_properties=device.description=$sink
set-default-sink $sink
EOF
  # The D-Bus warnings it logs without a session bus are harmless.
  if ! timeout 30 pulseaudio --daemonize=yes --system=no -n -F "$dir/default.pa" \
      --exit-idle-time=-1 --disallow-exit --use-pid-file=yes \
      --log-target="newfile:$dir/pulseaudio.log" </dev/null >/dev/null 2>&1 9>&-; then
    fail "pulseaudio would not start: $(grep -E '^E:' "$dir/pulseaudio.log" 2>/dev/null | tail -n 1 || true) (log: $dir/pulseaudio.log)"
  fi
  for _ in $(seq 1 50); do
    reachable && break
    sleep 0.1
  done
  reachable || fail "pulseaudio started but does not answer on $socket (log: $dir/pulseaudio.log)"
fi

# The null sink and its default status, re-established if someone changed them.
if ! pactl list short sinks 2>/dev/null | awk '{print $2}' | grep -qx "$sink"; then
  pactl load-module module-null-sink "sink_name=$sink" "sink_properties=device.description=$sink" >/dev/null 2>&1 ||
    fail "cannot load module-null-sink into the server on $socket"
fi
pactl set-default-sink "$sink" >/dev/null 2>&1 || fail "cannot make $sink the default sink"
info="$(pactl info 2>/dev/null)"
default_sink="$(sed -n 's/^Default Sink: //p' <<<"$info")"
[ "$default_sink" = "$sink" ] || fail "the default sink is \"$default_sink\", not \"$sink\""
version="$(sed -n 's/^Server Version: //p' <<<"$info")"
spec="$(pactl list short sinks 2>/dev/null | awk -v s="$sink" '$2 == s {print $4, $5, $6}')"

# ALSA's default PCM must go to PulseAudio: through Debian's 99-pulse.conf hook if it works.
alsa_is_pulse() {
  # aplay -L prints the "default" PCM's description from whichever definition won.
  command -v aplay >/dev/null 2>&1 || return 0  # cannot check without alsa-utils; assume the hook
  timeout 10 aplay -L 2>/dev/null | awk 'p {print; exit} $0 == "default" {p = 1}' | grep -qi pulse
}
exports=("PULSE_SERVER=$PULSE_SERVER" "PULSE_COOKIE=$PULSE_COOKIE")
if ! alsa_is_pulse; then
  alsa_conf="${ALSA_CONFIG_PATH:-/usr/share/alsa/alsa.conf}"
  alsa_conf="${alsa_conf%%:*}"
  [ -r "$alsa_conf" ] || fail "ALSA's default PCM is not PulseAudio and $alsa_conf is missing"
  cat >"$dir/asound-pulse.conf" <<'EOF'
# Written by start-pulseaudio.sh: ALSA's default PCM and mixer are PulseAudio.
pcm.!default { type pulse hint { show on description "PulseAudio (avspeech test server)" } }
ctl.!default { type pulse }
EOF
  export ALSA_CONFIG_PATH="$alsa_conf:$dir/asound-pulse.conf"
  alsa_is_pulse || fail "ALSA's default PCM does not go to PulseAudio even with $dir/asound-pulse.conf (is libasound2-plugins installed?)"
  exports+=("ALSA_CONFIG_PATH=$ALSA_CONFIG_PATH")
fi

line="start-pulseaudio: ok: PulseAudio ${version:-?} $how on $socket, default sink $sink (${spec:-?}); clients need: export ${exports[*]}"
if [ "$print_env" = 1 ]; then
  for e in "${exports[@]}"; do echo "export $e"; done
  echo "$line" >&2
else
  echo "$line"
fi
