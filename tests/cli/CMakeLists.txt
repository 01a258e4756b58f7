# The forward-simulation commands end to end, through build/ejectid.
ejectid_test(forward_commands_test forward_commands_test.cc LIBS nlohmann_json::nlohmann_json)
# identify --also: bad input (fast), and a joint run folder end to end (slow).
ejectid_test(identify_also_test identify_also_test.cc)
ejectid_test(identify_also_run_test identify_also_run_test.cc LIBS nlohmann_json::nlohmann_json
             LABELS slow)
# Progress on a log file, --force replacing a run, the simulation page.
ejectid_test(signoff_commands_test signoff_commands_test.cc LIBS nlohmann_json::nlohmann_json)
