# test_centring runs a step of each method; test_scheme_registry finds every scheme registered.
mfsoil_module_tests(scenario LIBS mfsoil_sparc mfsoil_fpm mfsoil_homogeneous)
