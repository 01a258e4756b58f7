# The forward-simulation commands end to end, through build/ejectid.
ejectid_test(forward_commands_test forward_commands_test.cc)
