# lvi_lcm_cpp(<target> PACKAGE <pkg> FILES <a.lcm> ...)
#   Runs lcm-gen --cpp at build time and exposes the headers through an INTERFACE target.
#   Files are listed explicitly (never globbed) so adding a type is a reviewed change.
# lvi_lcm_java(<target> PACKAGE <pkg> FILES ... JAR <name>)
#   Runs lcm-gen --java and compiles a jar for lcm-spy (needs Java and liblcm-java).
function(lvi_lcm_cpp target)
  cmake_parse_arguments(ARG "" "PACKAGE" "FILES" ${ARGN})
  set(out_dir "${CMAKE_CURRENT_BINARY_DIR}/cpp")
  set(headers)
  foreach(f IN LISTS ARG_FILES)
    get_filename_component(abs "${f}" ABSOLUTE)
    get_filename_component(name "${f}" NAME_WE)
    set(hpp "${out_dir}/${ARG_PACKAGE}/${name}.hpp")
    add_custom_command(
      OUTPUT "${hpp}"
      COMMAND "${LCM_GEN_EXECUTABLE}" --cpp --cpp-hpath "${out_dir}" "${abs}"
      DEPENDS "${abs}"
      COMMENT "lcm-gen --cpp ${name}.lcm"
      VERBATIM)
    list(APPEND headers "${hpp}")
  endforeach()
  add_custom_target(${target}_gen DEPENDS ${headers})
  add_library(${target} INTERFACE)
  add_dependencies(${target} ${target}_gen)
  target_include_directories(${target} SYSTEM INTERFACE "${out_dir}")
  target_link_libraries(${target} INTERFACE PkgConfig::LCM)
endfunction()

function(lvi_lcm_java target)
  cmake_parse_arguments(ARG "" "PACKAGE;JAR" "FILES" ${ARGN})
  find_package(Java COMPONENTS Development)
  find_file(LCM_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)
  if(NOT Java_FOUND OR NOT LCM_JAR)
    # The README promises lcm-spy with our types (tools/spy.sh, tests/tools/spy_test.sh).
    message(FATAL_ERROR "lcm-spy types jar: needs a JDK and liblcm-java (tools/install-deps.sh), "
                        "or configure with -DLVI_BUILD_JAVA=OFF")
  endif()
  include(UseJava)
  set(out_dir "${CMAKE_CURRENT_BINARY_DIR}/java")
  set(sources)
  foreach(f IN LISTS ARG_FILES)
    get_filename_component(abs "${f}" ABSOLUTE)
    get_filename_component(name "${f}" NAME_WE)
    set(java "${out_dir}/${ARG_PACKAGE}/${name}.java")
    add_custom_command(
      OUTPUT "${java}"
      COMMAND "${LCM_GEN_EXECUTABLE}" --java --jpath "${out_dir}" "${abs}"
      DEPENDS "${abs}"
      COMMENT "lcm-gen --java ${name}.lcm"
      VERBATIM)
    list(APPEND sources "${java}")
  endforeach()
  add_jar(${target} SOURCES ${sources} INCLUDE_JARS "${LCM_JAR}" OUTPUT_NAME ${ARG_JAR})
endfunction()

# lvi_lcm_python(<target> PACKAGE <pkg> FILES ... OUT_DIR <dir>)
#   Runs lcm-gen --python into <dir>/<pkg> (the Python package lvictl reads event logs with).
function(lvi_lcm_python target)
  cmake_parse_arguments(ARG "" "PACKAGE;OUT_DIR" "FILES" ${ARGN})
  set(outputs)
  foreach(f IN LISTS ARG_FILES)
    get_filename_component(abs "${f}" ABSOLUTE)
    get_filename_component(name "${f}" NAME_WE)
    set(py "${ARG_OUT_DIR}/${ARG_PACKAGE}/${name}.py")
    add_custom_command(
      OUTPUT "${py}"
      COMMAND "${LCM_GEN_EXECUTABLE}" --python --ppath "${ARG_OUT_DIR}" "${abs}"
      DEPENDS "${abs}"
      COMMENT "lcm-gen --python ${name}.lcm"
      VERBATIM)
    list(APPEND outputs "${py}")
  endforeach()
  add_custom_target(${target} DEPENDS ${outputs})
endfunction()
