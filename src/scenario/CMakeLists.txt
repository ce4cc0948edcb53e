# Lab-test scenarios: apparatus, loading program, scheme interface and registry, the run loop and its
# observers. mfsoil_solve: the nonlinear step (nonlinear_step.hpp), and the registry reads the [solver]
# table of the schemes with linear solves. nlohmann_json: summary.json.
mfsoil_module(scenario PUBLIC mfsoil_material mfsoil_element mfsoil_wmls mfsoil_cloud mfsoil_io mfsoil_solve PRIVATE fmt::fmt
              nlohmann_json::nlohmann_json)
# summary.json records the version of the program that wrote it.
if(TARGET mfsoil_scenario)
  target_compile_definitions(mfsoil_scenario PRIVATE MFSOIL_VERSION="${PROJECT_VERSION}")
endif()
