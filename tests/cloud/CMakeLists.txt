mfsoil_module_tests(cloud)
