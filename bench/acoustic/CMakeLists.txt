# The acoustic check: timeline boundaries and the mouth's motion against the recording
# itself, independent of eSpeak NG. The library is also built for the tests (the detector's
# own test, the frame-level lips test) when the benchmarks are not.
add_library(avspeech_acoustic STATIC
  acoustic_check.cpp
  band_levels.cpp
  fft.cpp
  glottal_period.cpp
  level_change.cpp
  short_time_spectrum.cpp
  spectral_shape.cpp
  spectral_transition.cpp)
target_include_directories(avspeech_acoustic PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_acoustic PUBLIC avspeech_common PRIVATE avspeech_warnings)

if(AVSPEECH_BENCHMARKS)
  add_executable(avspeech_acoustic_check main.cpp photo_lips.cpp)
  # (the display's painter: the photo face's lips are judged on its pixels)
  target_link_libraries(avspeech_acoustic_check PRIVATE avspeech_acoustic avspeech_common avspeech_face_paint avspeech_warnings)
endif()
