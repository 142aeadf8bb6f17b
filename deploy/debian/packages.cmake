# The .deb packages, made by `cpack` in a build directory from its install rules (no second
# build): avspeech-data (architecture-independent), avspeech-server, avspeech-display and
# avspeech-cli. Library dependencies come from dpkg-shlibdeps; the rest are listed here.
# Install them on Debian 12 with: apt-get install ./avspeech-*.deb
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME avspeech)
set(CPACK_PACKAGE_VENDOR "avspeech")
set(CPACK_PACKAGE_CONTACT "avspeech maintainers <avspeech@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "speech with a talking face, in sync on every frame")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL data server display cli speechd)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
set(CPACK_DEBIAN_PACKAGE_SECTION sound)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_ENABLE_COMPONENT_DEPENDS ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_DEBIAN_COMPRESSION_TYPE gzip)  # fast to make in CI; the packages are small

set(debian_dir ${CMAKE_CURRENT_LIST_DIR})

set(CPACK_COMPONENT_DATA_DESCRIPTION "avspeech data files: IPA to viseme mapping, faces, protocol definitions, documentation")
set(CPACK_DEBIAN_DATA_PACKAGE_NAME avspeech-data)
set(CPACK_DEBIAN_DATA_PACKAGE_ARCHITECTURE all)
set(CPACK_DEBIAN_DATA_PACKAGE_SHLIBDEPS OFF)

set(CPACK_COMPONENT_SERVER_DESCRIPTION "avspeech speech server (avspeechd)\n eSpeak NG speech played through PortAudio, with its audio clock and phoneme/viseme\n timeline published over TCP to talking-face displays. Runs as the systemd service\n avspeechd.service, configured in /etc/avspeech/avspeechd.conf.")
set(CPACK_COMPONENT_SERVER_DEPENDS data)
set(CPACK_DEBIAN_SERVER_PACKAGE_NAME avspeech-server)
set(CPACK_DEBIAN_SERVER_PACKAGE_DEPENDS "espeak-ng-data, adduser")
set(CPACK_DEBIAN_SERVER_PACKAGE_CONTROL_EXTRA
    ${debian_dir}/avspeech-server/postinst ${debian_dir}/avspeech-server/prerm
    ${debian_dir}/avspeech-server/postrm ${debian_dir}/avspeech-server/conffiles)

set(CPACK_COMPONENT_DISPLAY_DESCRIPTION "avspeech talking-face display (avspeech-display)\n An SDL2 face whose mouth follows the speech of an avspeechd server on every frame,\n in a window, full screen on a kiosk (avspeech-display.service) or headless.")
set(CPACK_COMPONENT_DISPLAY_DEPENDS data)
set(CPACK_DEBIAN_DISPLAY_PACKAGE_NAME avspeech-display)
set(CPACK_DEBIAN_DISPLAY_PACKAGE_DEPENDS "fonts-dejavu-core")
set(CPACK_DEBIAN_DISPLAY_PACKAGE_CONTROL_EXTRA
    ${debian_dir}/avspeech-display/postinst ${debian_dir}/avspeech-display/prerm
    ${debian_dir}/avspeech-display/postrm ${debian_dir}/avspeech-display/conffiles)

set(CPACK_COMPONENT_CLI_DESCRIPTION "avspeech command-line tool and Python client\n avspeech: speak, render or list voices offline; say, pause, stop, calibrate and more\n on a running avspeechd; fleet commands through an MQTT broker. The Python client (library\n avspeech_client.py, command line avspeech_cli.py) is in /usr/share/avspeech/python.")
set(CPACK_COMPONENT_CLI_DEPENDS data)
set(CPACK_DEBIAN_CLI_PACKAGE_NAME avspeech-cli)
set(CPACK_DEBIAN_CLI_PACKAGE_DEPENDS "espeak-ng-data")
set(CPACK_DEBIAN_CLI_PACKAGE_SUGGESTS "python3, python3-protobuf, python3-paho-mqtt")

set(CPACK_COMPONENT_SPEECHD_DESCRIPTION "avspeech output module for speech-dispatcher (sd_avspeech)\n Everything speech-dispatcher speaks (the Orca screen reader, spd-say, the browsers'\n speechSynthesis) spoken through avspeechd, with its talking face. speech-dispatcher finds\n the module by itself; configured in /etc/speech-dispatcher/modules/avspeech.conf.")
set(CPACK_DEBIAN_SPEECHD_PACKAGE_NAME avspeech-speechd)
set(CPACK_DEBIAN_SPEECHD_PACKAGE_DEPENDS "speech-dispatcher (>= 0.11)")
set(CPACK_DEBIAN_SPEECHD_PACKAGE_SUGGESTS "avspeech-server")
set(CPACK_DEBIAN_SPEECHD_PACKAGE_CONTROL_EXTRA ${debian_dir}/avspeech-speechd/conffiles)

include(CPack)
