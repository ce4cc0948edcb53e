# Tests of the command line run the program itself ($MFSOIL_BIN).
mfsoil_module_tests(app LIBS mfsoil_all)
