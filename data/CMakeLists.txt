# The data files every program reads (the IPA→viseme mapping, the faces), installed where
# common/data_files.cpp looks beside an installed binary: <prefix>/share/avspeech.
install(DIRECTORY visemes faces speech
        DESTINATION ${CMAKE_INSTALL_DATADIR}/avspeech
        COMPONENT data
        FILES_MATCHING PATTERN "*.json")
# The browser display and control page (avspeechd --web-listen serves them).
install(DIRECTORY web
        DESTINATION ${CMAKE_INSTALL_DATADIR}/avspeech
        COMPONENT data
        FILES_MATCHING PATTERN "*.html" PATTERN "*.js" PATTERN "*.css" PATTERN "*.svg" PATTERN "*.wasm")
