# The systemd units, with the paths of the binaries and configs filled in at install time
# (the variables come from the top-level CMakeLists.txt's install-time directory rule).
set(units_out ${CMAKE_CURRENT_BINARY_DIR}/installed)
function(avspeech_install_unit template kind component)
  get_filename_component(unit ${template} NAME_WLE)
  set(source ${CMAKE_CURRENT_SOURCE_DIR}/${template})
  set(configured ${units_out}/${kind}/${unit})
  install(CODE "
    set(AVSPEECH_BIN_DIR \"\${avspeech_bin_path}\")
    set(AVSPEECH_CONFIG_DIR \"\${avspeech_config_path}\")
    configure_file(\"${source}\" \"${configured}\" @ONLY)
    file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/\${avspeech_systemd_dir}/${kind}\" TYPE FILE FILES \"${configured}\")"
    COMPONENT ${component})
endfunction()

avspeech_install_unit(avspeechd.service.in system server)
avspeech_install_unit(avspeech-display.service.in system display)
avspeech_install_unit(user/avspeech-display.service.in user display)
