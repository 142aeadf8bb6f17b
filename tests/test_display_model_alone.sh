#!/usr/bin/env bash
# ctest-labels: unit
# The client core that the browser display (client/web) compiles to WebAssembly
# (avspeech_display_model: the display model, the frame composer, the motion models) stands
# alone: a program of it alone (client/core/display_model_alone.cpp) links without
# libprotobuf, Boost or SDL, calls no socket or thread function, and composes the frames it
# should.
set -euo pipefail
program="$AVSPEECH_BUILD_DIR/client/core/avspeech_display_model_alone"
[ -x "$program" ] || { echo "FAIL: $program was not built"; exit 1; }
fail=0

needed=$(readelf -d "$program" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
echo "dynamic dependencies:" $needed
for library in libprotobuf libboost libSDL2 libespeak libportaudio libmosquitto; do
  if grep -q "^$library" <<< "$needed"; then echo "FAIL: it needs $library"; fail=1; fi
done

undefined=$(nm -D --undefined-only "$program" | awk '{print $NF}' | sed 's/@.*//')
for symbol in socket connect accept bind listen recv recvmsg recvfrom send sendmsg sendto epoll_wait poll select \
              pthread_create; do
  if grep -qx "$symbol" <<< "$undefined"; then echo "FAIL: it calls $symbol"; fail=1; fi
done
if grep -qi protobuf <<< "$undefined"; then echo "FAIL: it refers to protobuf symbols"; fail=1; fi

if ! "$program"; then echo "FAIL: the core alone composed wrong frames"; fail=1; fi
exit $fail
