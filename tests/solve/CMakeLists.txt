# The linear solvers on the systems the schemes give them: a small SPARC Jacobian and an FPM system.
mfsoil_module_tests(solve LIBS mfsoil_sparc mfsoil_fpm mfsoil_scenario)
