# test_centring runs a step of each method.
mfsoil_module_tests(scenario LIBS mfsoil_sparc mfsoil_fpm)
