# The concealed-effect proof of the diagnosis (slow end-to-end tests; the
# study programs built on the same library are in tools/).
ejectid_test(concealed_effects_test concealed_effects_test.cc LIBS ejectid_concealed ejectid_reports LABELS slow)
ejectid_test(identify_recovery_test identify_recovery_test.cc LIBS ejectid_concealed LABELS slow)
# Several films in one fit (identify --also): shared seat, each film's own nuisances.
ejectid_test(identify_joint_test identify_joint_test.cc LIBS ejectid_concealed LABELS slow)
# The diagnosis' refit from several starts along the effect (late parachutes).
ejectid_test(refit_starts_test refit_starts_test.cc LIBS ejectid_concealed LABELS slow)
