# The oracle's own physics checks (Python: Debian's numpy, scipy, PyYAML).
find_program(ORACLE_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(ORACLE_PYTHON)
  add_test(NAME oracle_seatsim_test
           COMMAND ${ORACLE_PYTHON} -m unittest -v test_seatsim
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(oracle_seatsim_test PROPERTIES TIMEOUT 120 LABELS oracle)
endif()
# A concealed effect on film from the oracle's physics, every open form drawn
# at random (oracle seed 9503, its headrest record), named with --free-forms.
if(ORACLE_PYTHON AND TARGET ejectid)
  add_test(NAME OracleForms.AHeadrestChargeUnderRandomFormsIsNamed
           COMMAND ${ORACLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/named_under_forms.py $<TARGET_FILE:ejectid>
                   ${CMAKE_CURRENT_BINARY_DIR}/named_under_forms --seed 9503010 --effect headrest_impulse)
  set_tests_properties(OracleForms.AHeadrestChargeUnderRandomFormsIsNamed PROPERTIES TIMEOUT 900 LABELS "slow;oracle")
  # Seed 9702's null-00: the open forms' misfit alone gives time_scale a
  # likelihood ratio of 20 where the nominal fit shows no long mismatch.
  add_test(NAME OracleForms.ANullWhoseFormsGiveAnEffectARatioOf20NamesNone
           COMMAND ${ORACLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/named_under_forms.py $<TARGET_FILE:ejectid>
                   ${CMAKE_CURRENT_BINARY_DIR}/null_under_forms --seed 9702000 --effect none)
  set_tests_properties(OracleForms.ANullWhoseFormsGiveAnEffectARatioOf20NamesNone PROPERTIES TIMEOUT 900 LABELS "slow;oracle")
  # Seed 9903's null-04: the oracle's side tables perturbed (rolling and
  # yawing moments at zero sideslip) turn the seat out of the plane; with
  # no side_asymmetry in the library, a roll impulse at rail exit was named.
  add_test(NAME OracleForms.ASeatTurnedByItsSideTablesNamesNoImpulse
           COMMAND ${ORACLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/named_under_forms.py $<TARGET_FILE:ejectid>
                   ${CMAKE_CURRENT_BINARY_DIR}/turned_null --seed 9903004 --effect none)
  set_tests_properties(OracleForms.ASeatTurnedByItsSideTablesNamesNoImpulse PROPERTIES TIMEOUT 600 LABELS oracle)
endif()
# A step catapult on the oracle's film (seed 9922's null-01, its digitised
# record stored): the nominal fit with the open forms free reaches the noise
# (x, z 2.0 mm, pitch 0.19 deg RMS; the film's error is 1.7-2.2 mm, 0.13-0.19
# deg). A fit whose rise may reach 0 stopped there at x 25.7 mm, 3.3 deg.
if(ORACLE_PYTHON AND TARGET ejectid)
  add_test(NAME OracleFilm.AStepCatapultIsFittedToTheFilmsNoise
           COMMAND ${ORACLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/fit_recorded.py $<TARGET_FILE:ejectid>
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/film9922_null01 ${CMAKE_CURRENT_BINARY_DIR}/film9922_null01
                   --max-xz-mm 3 --max-pitch-deg 0.25)
  set_tests_properties(OracleFilm.AStepCatapultIsFittedToTheFilmsNoise PROPERTIES TIMEOUT 300 LABELS oracle)
endif()
# Seed 9925's 3 m/s headwind on film (its digitised record stored): the mass,
# first on its score, is refitted and fails; the vertical wind and the
# parachutes' drag, which imitate it, come next on their own scores, so the
# headwind, ranked by its score beside the mass, is refitted instead and named
# (2.8 +- 0.4 m/s). Refitted on their own scores, the three named a downdraft.
if(ORACLE_PYTHON AND TARGET ejectid)
  add_test(NAME OracleFilm.ACandidateLikeOneRefittedGivesWayToOneOfAnotherShape
           COMMAND ${ORACLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/fit_recorded.py $<TARGET_FILE:ejectid>
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/film9925_headwind ${CMAKE_CURRENT_BINARY_DIR}/film9925_headwind
                   --names undeclared_wind)
  set_tests_properties(OracleFilm.ACandidateLikeOneRefittedGivesWayToOneOfAnotherShape PROPERTIES TIMEOUT 300 LABELS oracle)
endif()
