mfsoil_module_tests(wmls)
