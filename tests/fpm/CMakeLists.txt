# FPM tests run whole lab tests on small clouds and compare with the element test.
mfsoil_module_tests(fpm LIBS mfsoil_scenario)
