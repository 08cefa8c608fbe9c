# The Python module `wiser` (docs/python.md): wiser_env, the environment and
# vector environment over the C++ libraries (no Python in it; `wiser bench env`
# and the module share it), and _wiser, the pybind11 extension, which with the
# pure-Python package python/wiser/ is copied into build/python/: the one
# PYTHONPATH=build/python a user sets. wiser_policy.py (policies/python/) is
# copied beside it, as evaluate() takes the policy forms that serve() takes.
add_library(wiser_env environment.cc)
target_link_libraries(wiser_env PUBLIC wiser_benchmark wiser_reports)
wiser_headers(wiser_env)

# Built for Debian's /usr/bin/python3 (what the tests and docs use), whatever
# python3 comes first on PATH (pyenv, a virtual environment).
set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module wiser is built for")
find_package(pybind11 2.10 CONFIG)
if(pybind11_FOUND)
  set(wiser_python_dir ${PROJECT_BINARY_DIR}/python)
  pybind11_add_module(_wiser module.cc)
  target_link_libraries(_wiser PRIVATE wiser_env)
  wiser_headers(_wiser)
  set_target_properties(_wiser PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${wiser_python_dir}/wiser)
  # The pure-Python half, copied at every build so an edit is picked up.
  file(GLOB wiser_python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/wiser/*.py)
  add_custom_target(wiser_python_package ALL
    COMMAND ${CMAKE_COMMAND} -E make_directory ${wiser_python_dir}/wiser
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${wiser_python_sources} ${wiser_python_dir}/wiser/
    COMMAND ${CMAKE_COMMAND} -E copy_if_different
            ${PROJECT_SOURCE_DIR}/policies/python/wiser_policy.py ${wiser_python_dir}/
    DEPENDS ${wiser_python_sources} ${PROJECT_SOURCE_DIR}/policies/python/wiser_policy.py
    COMMENT "Python package wiser -> ${wiser_python_dir}")
  add_dependencies(_wiser wiser_python_package)
else()
  message(STATUS "pybind11 not found (Debian: pybind11-dev): the Python module wiser is not built")
endif()
