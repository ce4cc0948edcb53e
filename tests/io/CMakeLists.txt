mfsoil_module_tests(io)
