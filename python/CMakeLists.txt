# The Python module `slgp` (docs/PYTHON.md): pybind11 over the libraries and
# the command line (app/cli_app.h), built into BUILD/python/slgp/ beside the
# package's Python files, so `PYTHONPATH=BUILD/python python3 -c "import slgp"`
# works after `./setup.sh`. The interpreter is Debian's /usr/bin/python3,
# whose numpy and pytest come from Debian's packages (SLGP_PYTHON overrides).
if(NOT SLGP_PYTHON AND EXISTS /usr/bin/python3)
  set(SLGP_PYTHON /usr/bin/python3)
endif()
set(SLGP_PYTHON "${SLGP_PYTHON}" CACHE FILEPATH "The Python interpreter the module is built for")
set(Python_EXECUTABLE "${SLGP_PYTHON}")
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)

set(SLGP_PYTHON_PACKAGE "${CMAKE_BINARY_DIR}/python/slgp")
pybind11_add_module(_slgp MODULE
  src/module.cpp
  src/interrupt.cpp
  src/arrays.cpp
  src/maze_env.cpp
  src/models.cpp
  src/planner.cpp
  src/commands.cpp
)
target_link_libraries(_slgp PRIVATE slgp_cli slgp_options)
# (The unity build compiles its files as one: 35-38 s on 2 cores, against 44 s file by file.)
set_target_properties(_slgp PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${SLGP_PYTHON_PACKAGE}")

# The package's Python files, copied beside the extension.
set(python_files __init__.py gym.py torch_models.py)
set(copied)
foreach(file IN LISTS python_files)
  add_custom_command(OUTPUT "${SLGP_PYTHON_PACKAGE}/${file}"
                     COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_SOURCE_DIR}/slgp/${file}" "${SLGP_PYTHON_PACKAGE}/${file}"
                     DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/slgp/${file}")
  list(APPEND copied "${SLGP_PYTHON_PACKAGE}/${file}")
endforeach()
add_custom_target(slgp_python ALL DEPENDS _slgp ${copied})

if(SLGP_BUILD_TESTS)
  # One CTest test per pytest file, so `ctest -j` runs them side by side.
  file(GLOB python_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py")
  foreach(test_file IN LISTS python_tests)
    get_filename_component(test_name "${test_file}" NAME_WE)
    add_test(NAME "python.${test_name}"
             COMMAND "${SLGP_PYTHON}" -m pytest -q -p no:cacheprovider "${test_file}"
             WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}")
    set_tests_properties("python.${test_name}" PROPERTIES
                         ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SLGP_BUILD_DIR=${CMAKE_BINARY_DIR};OMP_NUM_THREADS=1"
                         LABELS python
                         # pytest exits 5 when it collected nothing to run: a
                         # module skipped whole (test_torch without torch) is
                         # reported as skipped, not as a failure.
                         SKIP_RETURN_CODE 5)
  endforeach()
endif()
