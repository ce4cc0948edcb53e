# The PETSc solver layer on the systems the schemes give it: SPARC's Jacobian and FPM's matrix.
mfsoil_module_tests(solve LIBS mfsoil_sparc mfsoil_fpm mfsoil_scenario)
