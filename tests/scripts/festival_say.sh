#!/usr/bin/env bash
# Speaks a text with festival, a synthesizer other than eSpeak NG that says where each of its
# phones lies: the ground truth for lip sync of audio from elsewhere (tests, bench/any_voice).
#   festival_say.sh TEXT_FILE VOICE OUT_PREFIX   -> OUT_PREFIX.wav and OUT_PREFIX.segs
# VOICE: kal or ked (US English diphone voices, 16 kHz) or slt (HTS, 32 kHz). OUT_PREFIX.segs
# holds festival's segments: a "#" line, then "END_SECONDS 100 PHONE" per phone (radio phone
# names, "pau" for silence), each phone ending at its time and starting at the one before.
set -euo pipefail
text_file=$1 voice=$2 out=$3
case "$voice" in
  kal) voice_call=voice_kal_diphone ;;
  ked) voice_call=voice_ked_diphone ;;
  slt) voice_call=voice_cmu_us_slt_arctic_hts ;;
  *) echo "festival_say.sh: unknown voice $voice (kal, ked, slt)" >&2; exit 2 ;;
esac
escaped=$(tr '\n' ' ' < "$text_file" | sed 's/\\/\\\\/g; s/"/\\"/g')
script=$(mktemp --suffix=.scm)
trap 'rm -f "$script"' EXIT
cat > "$script" <<SCHEME
($voice_call)
(set! utt (Utterance Text "$escaped"))
(utt.synth utt)
(utt.save.wave utt "$out.wav" 'riff)
(utt.save.segs utt "$out.segs")
SCHEME
festival -b "$script"
[ -s "$out.wav" ] && [ -s "$out.segs" ] || { echo "festival_say.sh: festival wrote nothing for $voice" >&2; exit 1; }
