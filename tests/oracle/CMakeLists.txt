# The oracle's own physics checks (Python: Debian's numpy, scipy, PyYAML).
find_program(ORACLE_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(ORACLE_PYTHON)
  add_test(NAME oracle_seatsim_test
           COMMAND ${ORACLE_PYTHON} -m unittest -v test_seatsim
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(oracle_seatsim_test PROPERTIES TIMEOUT 120 LABELS oracle)
endif()
