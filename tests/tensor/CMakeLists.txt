mfsoil_module_tests(tensor)
