#pragma once
// aubio's objects (Debian's libaubio: the prosody track's pitch detector, the spectral
// envelope's FFT) owned by unique_ptrs that free them with aubio's own del_ functions.
#include <memory>

#include <aubio/aubio.h>

namespace avspeech::aubio {

struct Free {
  void operator()(aubio_pitch_t* p) const { del_aubio_pitch(p); }
  void operator()(aubio_fft_t* f) const { del_aubio_fft(f); }
  void operator()(fvec_t* v) const { del_fvec(v); }
};
using Pitch = std::unique_ptr<aubio_pitch_t, Free>;
using Fft = std::unique_ptr<aubio_fft_t, Free>;
using Vector = std::unique_ptr<fvec_t, Free>;

}  // namespace avspeech::aubio
