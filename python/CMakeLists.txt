# The Python package lvictl (docs/PYTHON.md): the extension module lvictl._lvictl (nanobind), the
# pure-Python part (python/lvictl/*.py), the generated stubs (_lvictl.pyi, nanobind's stubgen) and
# lcm-gen's Python types (package lvi, generated in lcmtypes/ from the same .lcm files as C++).
#
# Layout in the build tree: <build>/python/lvictl/ (importable with PYTHONPATH=<build>/python;
# the tests and tools/reproduce.sh do that), the data through <build>/share/lvictl. Installed by
# `pip install .` (scikit-build-core, pyproject.toml): site-packages/lvictl with models/,
# scenarios/ and config/ under lvictl/data.
#
# The interpreter: $LVI_VENV/bin/python (default /opt/lvictl/venv, made by tools/install-deps.sh
# from Debian's /usr/bin/python3 with nanobind, pytest and lcm from PyPI), or the one
# scikit-build-core runs.

# Every static library the module links is built position-independent (the module is a shared
# object); only these targets, so the executables keep their flags and their ccache entries.
function(lvi_make_pic target)
  if(NOT TARGET ${target})
    return()
  endif()
  get_target_property(_aliased ${target} ALIASED_TARGET)
  get_target_property(_imported ${target} IMPORTED)
  if(_aliased OR _imported)
    return()
  endif()
  get_target_property(_done ${target} LVI_PIC_VISITED)
  if(_done)
    return()
  endif()
  set_target_properties(${target} PROPERTIES LVI_PIC_VISITED TRUE)
  get_target_property(_type ${target} TYPE)
  if(_type STREQUAL "STATIC_LIBRARY" OR _type STREQUAL "OBJECT_LIBRARY")
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
  set(_deps)
  if(NOT _type STREQUAL "INTERFACE_LIBRARY")
    get_target_property(_l ${target} LINK_LIBRARIES)
    if(_l)
      list(APPEND _deps ${_l})
    endif()
  endif()
  get_target_property(_il ${target} INTERFACE_LINK_LIBRARIES)
  if(_il)
    list(APPEND _deps ${_il})
  endif()
  foreach(d IN LISTS _deps)
    if(d MATCHES "^\\$<LINK_ONLY:(.*)>$")
      set(d "${CMAKE_MATCH_1}")
    endif()
    lvi_make_pic(${d})
  endforeach()
endfunction()

if(NOT SKBUILD AND NOT DEFINED Python_EXECUTABLE)
  set(_venv "$ENV{LVI_VENV}")
  if(_venv STREQUAL "")
    set(_venv "/opt/lvictl/venv")
  endif()
  if(NOT EXISTS "${_venv}/bin/python")
    message(FATAL_ERROR "python: no ${_venv}/bin/python (tools/install-deps.sh makes it), or configure "
                        "with -DLVI_BUILD_PYTHON=OFF")
  endif()
  set(Python_EXECUTABLE "${_venv}/bin/python" CACHE FILEPATH "The interpreter lvictl is built for")
endif()
find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT RESULT_VARIABLE _nb_rc)
if(NOT _nb_rc EQUAL 0)
  message(FATAL_ERROR "python: ${Python_EXECUTABLE} has no nanobind (tools/install-deps.sh)")
endif()
find_package(nanobind CONFIG REQUIRED)
# NumPy's C headers (the module makes and reads arrays through NumPy's C API: convert.h).
execute_process(COMMAND "${Python_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE LVI_NUMPY_INCLUDE RESULT_VARIABLE _np_rc)
if(NOT _np_rc EQUAL 0)
  message(FATAL_ERROR "python: ${Python_EXECUTABLE} has no numpy")
endif()

set(LVI_PY_DIR "${CMAKE_BINARY_DIR}/python" CACHE INTERNAL "PYTHONPATH of the built lvictl package")
set(LVI_PY_EXECUTABLE "${Python_EXECUTABLE}" CACHE INTERNAL "The interpreter lvictl is built for")
set(LVI_PY_PKG "${LVI_PY_DIR}/lvictl")

# NOMINSIZE: the module's own sources at the build type's -O3, not nanobind's default -Os (the
# QP calls' argument checks and copies run per call: 0.86-0.88 of the overhead, docs/dev/PYTHON.md).
nanobind_add_module(_lvictl NB_STATIC NOMINSIZE
  src/module.cc src/bind_model.cc src/bind_qp.cc src/bind_control.cc src/bind_auth.cc)
target_link_libraries(_lvictl PRIVATE lvi_sim_core lvi_control lvi_model lvi_qp lvi_paths lvi_wire_auth
  nlohmann_json::nlohmann_json lvi_warnings)
target_include_directories(_lvictl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(_lvictl SYSTEM PRIVATE "${LVI_NUMPY_INCLUDE}")
# nanobind's headers as SYSTEM, like every other dependency's (LviWarnings.cmake: -Werror in CI).
get_target_property(_nb_inc nanobind-static INTERFACE_INCLUDE_DIRECTORIES)
set_target_properties(nanobind-static PROPERTIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${_nb_inc}")
set_target_properties(_lvictl PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${LVI_PY_PKG}")
foreach(t lvi_sim_core lvi_control lvi_model lvi_qp lvi_paths lvi_wire_auth)
  lvi_make_pic(${t})
endforeach()

# The pure-Python files, copied next to the module (one tree to import from).
file(GLOB _py_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/lvictl/*.py"
     "${CMAKE_CURRENT_SOURCE_DIR}/lvictl/py.typed")
set(_py_copies)
foreach(f IN LISTS _py_sources)
  get_filename_component(name "${f}" NAME)
  add_custom_command(OUTPUT "${LVI_PY_PKG}/${name}"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different "${f}" "${LVI_PY_PKG}/${name}"
    DEPENDS "${f}" VERBATIM)
  list(APPEND _py_copies "${LVI_PY_PKG}/${name}")
endforeach()
# The viewer (lvictl.view, docs/VIEWER.md): its Python files and its page's template and script.
file(GLOB_RECURSE _view_sources CONFIGURE_DEPENDS RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/lvictl"
     "${CMAKE_CURRENT_SOURCE_DIR}/lvictl/view/*.py" "${CMAKE_CURRENT_SOURCE_DIR}/lvictl/view/web/*")
foreach(rel IN LISTS _view_sources)
  add_custom_command(OUTPUT "${LVI_PY_PKG}/${rel}"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different "${CMAKE_CURRENT_SOURCE_DIR}/lvictl/${rel}" "${LVI_PY_PKG}/${rel}"
    DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/lvictl/${rel}" VERBATIM)
  list(APPEND _py_copies "${LVI_PY_PKG}/${rel}")
endforeach()
# The test suites' shared pytest plugin (a skip fails): next to the package, not installed.
add_custom_command(OUTPUT "${LVI_PY_DIR}/lvi_pytest_skip.py"
  COMMAND ${CMAKE_COMMAND} -E copy_if_different "${CMAKE_CURRENT_SOURCE_DIR}/testing/lvi_pytest_skip.py"
          "${LVI_PY_DIR}/lvi_pytest_skip.py"
  DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/testing/lvi_pytest_skip.py" VERBATIM)
list(APPEND _py_copies "${LVI_PY_DIR}/lvi_pytest_skip.py")
add_custom_target(lvictl_py ALL DEPENDS ${_py_copies} lvi_lcmtypes_python)
add_dependencies(_lvictl lvictl_py)

# Type stubs from the compiled module's signatures and docstrings.
# (stubs.pat: the signatures of the calls bound without nanobind, python/src/bind_qp.cc.)
nanobind_add_stub(lvictl_stub MODULE lvictl._lvictl OUTPUT "${LVI_PY_PKG}/_lvictl.pyi"
  PYTHON_PATH "${LVI_PY_DIR}" DEPENDS _lvictl lvictl_py PATTERN_FILE "${CMAKE_CURRENT_SOURCE_DIR}/stubs.pat")

if(SKBUILD)
  install(TARGETS _lvictl LIBRARY DESTINATION lvictl)
  install(FILES ${_py_sources} "${LVI_PY_PKG}/_lvictl.pyi" DESTINATION lvictl)
  install(DIRECTORY "${LVI_PY_DIR}/lvi" DESTINATION .)
  foreach(rel IN LISTS _view_sources)
    get_filename_component(_dir "${rel}" DIRECTORY)
    install(FILES "${CMAKE_CURRENT_SOURCE_DIR}/lvictl/${rel}" DESTINATION "lvictl/${_dir}")
  endforeach()
  foreach(d models scenarios config)
    install(DIRECTORY "${LVI_SOURCE_DIR}/${d}" DESTINATION lvictl/data)
  endforeach()
endif()

if(LVI_BUILD_TESTS)
  # One ctest per pytest file; pytest -rs -W error and a conftest that fails skipped tests:
  # a skip fails the ctest (tools/test.sh counts a skip as a failure).
  file(GLOB _py_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py")
  foreach(f IN LISTS _py_tests)
    get_filename_component(name "${f}" NAME_WE)
    add_test(NAME python_${name}
      COMMAND "${Python_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${f}")
    set_tests_properties(python_${name} PROPERTIES
      ENVIRONMENT "PYTHONPATH=${LVI_PY_DIR};LVI_BUILD_DIR=${CMAKE_BINARY_DIR};LVI_SOURCE_DIR=${LVI_SOURCE_DIR}"
      LABELS python)
  endforeach()
  # pip install . into a fresh venv: minutes, so only with tools/test.sh --full.
  option(LVI_PYTHON_INSTALL_TEST "Register python_pip_install (pip install . into a fresh venv)" OFF)
  if(LVI_PYTHON_INSTALL_TEST)
    add_test(NAME python_pip_install
      COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/tests/pip_install_test.sh" "${LVI_SOURCE_DIR}")
    set_tests_properties(python_pip_install PROPERTIES TIMEOUT 3600 LABELS python)
  endif()
endif()
