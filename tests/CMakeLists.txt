# End-to-end tests and tools that span stages, one block per area.

# Fuzzing: libFuzzer targets for the parsers (scripts/fuzz.sh).
if(EJECTID_FUZZ)
  add_subdirectory(fuzz)
endif()

# The calibration report rendered in headless Chromium.
add_subdirectory(report)

# The concealed-effect proof of the diagnosis.
# (slow tests and study tools only: left out with EJECTID_SLOW_TESTS=OFF)
if(EJECTID_SLOW_TESTS)
  add_subdirectory(diagnosis)
endif()

# Coverage of the forward simulation's percentile bands.
add_subdirectory(bands)

# The digitiser on the demo's kind of film, end to end.
add_subdirectory(film)

# Forward-simulation commands end to end.
add_subdirectory(cli)

# The independent second implementation of the seat's physics (Python), the
# oracle for the independent-physics suites: its own physics checks.
add_subdirectory(oracle)
