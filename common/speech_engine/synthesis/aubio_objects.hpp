#pragma once
// aubio's objects (Debian's libaubio: the prosody track's pitch detector, the spectral
// envelope's FFT, the transcript aligner's phase vocoder and MFCCs) owned by unique_ptrs that
// free them with aubio's own del_ functions.
#include <memory>

#include <aubio/aubio.h>

namespace avspeech::aubio {

struct Free {
  void operator()(aubio_pitch_t* p) const { del_aubio_pitch(p); }
  void operator()(aubio_fft_t* f) const { del_aubio_fft(f); }
  void operator()(fvec_t* v) const { del_fvec(v); }
  void operator()(cvec_t* v) const { del_cvec(v); }
  void operator()(aubio_pvoc_t* p) const { del_aubio_pvoc(p); }
  void operator()(aubio_mfcc_t* m) const { del_aubio_mfcc(m); }
};
using Pitch = std::unique_ptr<aubio_pitch_t, Free>;
using Fft = std::unique_ptr<aubio_fft_t, Free>;
using Vector = std::unique_ptr<fvec_t, Free>;
using Spectrum = std::unique_ptr<cvec_t, Free>;
using PhaseVocoder = std::unique_ptr<aubio_pvoc_t, Free>;
using Mfcc = std::unique_ptr<aubio_mfcc_t, Free>;

}  // namespace avspeech::aubio
