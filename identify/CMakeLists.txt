# The fit and the diagnosis: the only stage that links Ceres.
add_library(ejectid_identify fit.cc covariance.cc effects.cc diagnose.cc identify.cc
            simulator_jet.cc)
target_link_libraries(ejectid_identify PUBLIC ejectid_model ejectid_digitised Ceres::ceres
                      glog::glog fmt::fmt nlohmann_json::nlohmann_json)
set(EJECTID_STAGE_LIBS ${EJECTID_STAGE_LIBS} ejectid_identify PARENT_SCOPE)
